// Turns scripts/bench.sh's raw results into the Markdown tables of docs/benchmarks.md.
//
//   node summarize.mjs results.jsonl log_bench.json
//
// Timed processes are compared by CPU time (user + system, medians over the rounds): the machine is
// shared, and CPU time is the cost a reader puts on it. Wall times are shown beside them.
import fs from 'node:fs';

const [resultsPath, benchPath] = process.argv.slice(2);
if (!resultsPath) {
  console.error('usage: node summarize.mjs results.jsonl [log_bench.json]');
  process.exit(2);
}
const rows = fs.readFileSync(resultsPath, 'utf8').split('\n').filter(Boolean).map((l) => JSON.parse(l));
const gbench = benchPath && fs.existsSync(benchPath) ? JSON.parse(fs.readFileSync(benchPath, 'utf8')) : null;

const median = (xs) => {
  if (xs.length === 0) return NaN;
  const s = [...xs].sort((a, b) => a - b);
  const m = s.length >> 1;
  return s.length % 2 ? s[m] : (s[m - 1] + s[m]) / 2;
};
const cpu = (r) => r.user_s + r.sys_s;
const pick = (kind, compression) => rows.filter((r) => r.kind === kind && r.compression === compression);
const f = (x, digits = 0) => (Number.isFinite(x) ? x.toFixed(digits) : 'n/a');
const mbps = (bytes, s) => f(bytes / s / 1e6);
const ratio = (x) => (Number.isFinite(x) ? `${x.toFixed(2)}x` : 'n/a');
const share = (x) => (Number.isFinite(x) ? `${(100 * x).toFixed(1)}% (${(1 / x).toFixed(0)}x less)` : 'n/a');
const compressions = ['none', 'lz4', 'zstd'];
const problems = [];  // any benchmark that read less than the whole file makes the run fail
const out = [];
const line = (s = '') => out.push(s);
const table = (head, body) => {
  line(`| ${head.join(' | ')} |`);
  line(`|${head.map(() => '---').join('|')}|`);
  for (const r of body) line(`| ${r.join(' | ')} |`);
  line();
};

// Google Benchmark medians by run name ("StreamRead/none").
const gb = new Map();
for (const b of gbench?.benchmarks ?? []) {
  if (b.run_type === 'aggregate' && b.aggregate_name === 'median') gb.set(b.run_name, b);
}
if (gbench && gb.size === 0) {  // a single repetition has no aggregates
  for (const b of gbench.benchmarks) if (b.run_type === 'iteration') gb.set(b.run_name ?? b.name, b);
}
const gbRate = (name) => gb.get(name)?.bytes_per_second ?? NaN;

const machine = rows.find((r) => r.kind === 'machine');
if (machine) {
  line(`Machine: ${machine.nproc} cores, ${machine.cpu}, ${f(machine.mem_kb / 1048576, 1)} GiB, ${machine.os}, ` +
       `${machine.compiler}, ${machine.build_type}; load average at start ${machine.load}; ` +
       `source ${machine.commit}.`);
  line();
}

// Files and their check.
const files = {};
for (const c of compressions) {
  const w = pick('write', c)[0];
  const chk = pick('check', c)[0];
  if (w) files[c] = { ...w.out, check: chk?.out };
}
line('### Benchmark files');
line();
table(['file', 'mission', 'messages', 'payload MB', 'file MB', 'file / payload', 'read back'],
  compressions.filter((c) => files[c]).map((c) => {
    const x = files[c];
    const ok = x.check && x.check.complete && x.check.counts_match && x.check.messages === x.messages;
    if (!ok) problems.push(`${c}.auv did not read back whole`);
    return [`${c}.auv`, `${f(x.mission_s)} s`, x.messages, f(x.payload_bytes / 1e6), f(x.file_bytes / 1e6),
      f(x.file_bytes / x.payload_bytes, 3), ok ? `${x.check.messages} messages, complete` : 'MISMATCH'];
  }));

// Writes.
line('### Write');
line();
const sensorBps = 2 * 4096 * 2 * 10;
const cliPeer = (c) => {
  const r = pick('write_peer_cli', c)[0];
  return r ? mbps(files.none.file_bytes, cpu(r)) : 'n/a';
};
const copyPeer = pick('write_peer_copy', 'none')[0];
table(['compression', 'auvkit write, MB/s (CPU)', 'x real time (CPU)', 'compressor alone, MB/s (CPU)',
  'auvkit / compressor cost', 'to a file, MB/s (wall)', 'x real time (wall)', 'stock CLI on none.auv, MB/s (CPU)'],
  compressions.map((c) => {
    const w = gb.get(`Write/${c}`);
    const comp = gb.get(`Compress/${c}`);
    const file = files[c];
    return [c, f((w?.bytes_per_second ?? NaN) / 1e6), f(w?.realtime_x ?? NaN),
      comp ? f(comp.bytes_per_second / 1e6) : '-', comp ? ratio(comp.bytes_per_second / w.bytes_per_second) : '-',
      file ? f(file.payload_MBps) : 'n/a', file ? f(file.realtime_x) : 'n/a',
      c === 'none' ? (copyPeer ? `dd copy: ${mbps(files.none.file_bytes, copyPeer.wall_s)} (wall)` : 'n/a')
                   : `${c === 'zstd' ? 'zstd -3 -T1' : 'lz4 -1'}: ${cliPeer(c)}`];
  }));
line(`Real time = the sonar's ${f(sensorBps / 1e3, 1)} kB/s (2 x 4096 x 16 bit at 10 Hz); x real time counts ` +
     'mission seconds written per second.');
line();

// Streamed reads, process level.
line('### Streamed read: whole process, same run');
line();
const streamRows = compressions.map((c) => {
  const bytes = files[c]?.file_bytes ?? NaN;
  const cat = pick('cat', c), ours = pick('auvkit', c), peer = pick('mcap_core', c);
  const cc = median(cat.map(cpu)), oc = median(ours.map(cpu)), pc = median(peer.map(cpu));
  return { c, bytes, cc, oc, pc, cw: median(cat.map((r) => r.wall_s)), ow: median(ours.map((r) => r.wall_s)),
    pw: median(peer.map((r) => r.wall_s)), n: [cat.length, ours.length, peer.length],
    valid: ours.every((r) => r.out?.complete && r.out?.counts_match) && peer.every((r) => r.out?.complete &&
      r.out?.messages === files[c]?.messages) };
});
for (const r of streamRows) if (!r.valid) problems.push(`streamed read of ${r.c}.auv: a reader missed messages`);
table(['compression', 'file MB', 'cat: CPU s (MB/s)', 'auvkit: CPU s (MB/s)', '@mcap/core: CPU s (MB/s)',
  'auvkit / cat', 'auvkit / @mcap/core', 'wall s: cat, auvkit, @mcap/core', 'runs', 'all messages read'],
  streamRows.map((r) => [r.c, f(r.bytes / 1e6), `${f(r.cc, 3)} (${mbps(r.bytes, r.cc)})`,
    `${f(r.oc, 3)} (${mbps(r.bytes, r.oc)})`, `${f(r.pc, 2)} (${mbps(r.bytes, r.pc)})`, ratio(r.oc / r.cc),
    ratio(r.oc / r.pc), `${f(r.cw, 3)}, ${f(r.ow, 3)}, ${f(r.pw, 2)}`, r.n.join('/'), r.valid ? 'yes' : 'NO']));
line('MB/s are file bytes per CPU second (user + system) of the whole process, start-up included.');
line();

// In-process reads.
line('### Streamed read: in process (Google Benchmark, medians)');
line();
table(['compression', 'StreamRead MB/s', 'StreamReadNoCrc MB/s', 'RawRead MB/s (= cat)', 'RawReadTouch MB/s',
  'StreamRead / RawRead cost', 'StreamRead / RawReadTouch cost', 'StreamRead payload MB/s',
  'decompressor alone, payload MB/s'],
  compressions.map((c) => {
    const s = gbRate(`StreamRead/${c}`), n = gbRate(`StreamReadNoCrc/${c}`);
    const raw = gbRate(`RawRead/${c}`), rawt = gbRate(`RawReadTouch/${c}`);
    return [c, f(s / 1e6), f(n / 1e6), f(raw / 1e6), f(rawt / 1e6), ratio(raw / s), ratio(rawt / s),
      f((gb.get(`StreamRead/${c}`)?.payload_Bps ?? NaN) / 1e6), c === 'none' ? '-' : f(gbRate(`Decompress/${c}`) / 1e6)];
  }));
line('File bytes per CPU second of the benchmark thread (read(2) copies included); "cost" is the ratio of ' +
     'CPU times for the same file.');
line();

// Indexed window.
line('### Indexed read: a 60 s window from the middle vs the whole file');
line();
table(['compression', 'messages in window', 'chunks read / in file', 'auvkit window, in process (CPU ms)',
  'auvkit whole file, in process (CPU ms)', 'window / whole file', 'auvkit window, process: CPU s (wall)',
  '@mcap/core window, process: CPU s (wall)', 'auvkit / @mcap/core'],
  compressions.map((c) => {
    const w = pick('auvkit_window', c), p = pick('mcap_core_window', c);
    const g = gb.get(`IndexedWindow/${c}`), whole = gb.get(`StreamRead/${c}`);
    const wc = median(w.map(cpu)), pc = median(p.map(cpu));
    const agree = w.every((r) => r.out?.ok) && p.every((r, i) => r.out?.messages === w[i]?.out?.messages);
    if (!agree) problems.push(`indexed window of ${c}.auv: the readers disagree`);
    return [c, `${w[0]?.out?.messages ?? 'n/a'}${agree ? '' : ' (MISMATCH)'}`,
      `${w[0]?.out?.chunks_decompressed ?? '?'} / ${w[0]?.out?.chunks_in_file ?? '?'}`, f(g?.cpu_time ?? NaN, 1),
      f(whole?.cpu_time ?? NaN, 0), share((g?.cpu_time ?? NaN) / (whole?.cpu_time ?? NaN)),
      `${f(wc, 3)} (${f(median(w.map((r) => r.wall_s)), 3)})`,
      `${f(pc, 2)} (${f(median(p.map((r) => r.wall_s)), 2)})`, ratio(wc / pc)];
  }));
line('Process times include start-up, opening the file and reading its summary.');
line();

// Memory.
line('### Memory while streaming 100 MB to 10 GB');
line();
const mem = rows.filter((r) => r.kind === 'mem_read');
const rss = rows.filter((r) => r.kind === 'mem_rss');
table(['compression', 'file MB', 'messages', 'read MB/s (wall)', 'reader buffers MB (max_buffered_bytes)',
  'peak RSS MB (VmHWM)', 'peak RSS MB (GNU time)', 'read whole'],
  mem.map((r) => {
    const g = rss.find((x) => x.compression === r.compression && x.round === r.round);
    if (!(r.out.complete && r.out.counts_match)) problems.push(`memory run ${r.compression} ${r.round} MB: incomplete`);
    return [r.compression, f(r.out.file_bytes / 1e6), r.out.messages, f(r.out.file_bytes / r.wall_s / 1e6),
      f(r.out.max_buffered_bytes / 1e6, 1), f(r.out.vm_hwm_kb / 1024, 1), g ? f(g.max_rss_kb / 1024, 1) : 'n/a',
      r.out.complete && r.out.counts_match ? 'yes' : 'NO'];
  }));

// Goals.
line('### Goals');
line();
const none = streamRows[0];
const inProc = gbRate('StreamRead/none');
const zstdWrite = gb.get('Write/zstd')?.realtime_x ?? NaN;
const zstdFile = files.zstd?.realtime_x ?? NaN;
const memOf = (c) => mem.filter((r) => r.compression === c);
const memSpread = (c) => {
  const xs = memOf(c).map((r) => r.out.vm_hwm_kb);
  const mb = memOf(c).map((r) => r.out.file_bytes / 1e6);
  return xs.length ? `${f(Math.min(...xs) / 1024, 1)}-${f(Math.max(...xs) / 1024, 1)} MB peak RSS for ` +
    `${f(Math.min(...mb))}-${f(Math.max(...mb))} MB files` : 'n/a';
};
// Flat: the largest file's peak within 10% (or 1 MB) of the smallest's, for every compression measured.
const flat = ['none', 'zstd'].every((c) => {
  const xs = memOf(c).map((r) => r.out.vm_hwm_kb);
  return xs.length > 0 && Math.max(...xs) <= Math.max(1.1 * Math.min(...xs), Math.min(...xs) + 1024);
});
const reached10GB = mem.some((r) => r.out.file_bytes >= 9.9e9);
const yes = (b) => (b ? 'met' : 'NOT met');
table(['goal', 'measured', 'verdict'], [
  ['uncompressed streamed read >= 1 GB/s on one core',
    `${f(none.bytes / none.oc / 1e6)} MB/s whole process, ${f(inProc / 1e6)} MB/s in process`,
    yes(none.bytes / none.oc >= 1e9 && inProc >= 1e9)],
  ['uncompressed streamed read <= 2x the cost of reading the bytes',
    `${ratio(none.oc / none.cc)} of cat (process CPU); in process ${ratio(gbRate('RawRead/none') / inProc)} of ` +
    `a bare read(2) loop, ${ratio(gbRate('RawReadTouch/none') / inProc)} of read(2) plus the same pass over the bytes`,
    // The issue states the goal against cat; the in-process figures say where the cost goes.
    none.oc / none.cc <= 2
      ? (gbRate('RawRead/none') / inProc <= 2 ? 'met' : 'met against cat; not against a bare read(2) in process')
      : 'NOT met'],
  ['zstd write >= 100x real time', `${f(zstdWrite)}x (CPU, in process), ${f(zstdFile)}x (wall, to a file)`,
    yes(zstdWrite >= 100 && zstdFile >= 100)],
  ['memory flat from 100 MB to 10 GB', `none: ${memSpread('none')}; zstd: ${memSpread('zstd')}`,
    flat ? (reached10GB ? 'met' : 'flat so far (10 GB only with AUVKIT_BENCH_LARGE=1)') : 'NOT met'],
]);
for (const p of problems) line(`**PROBLEM: ${p}**`);
console.log(out.join('\n'));
process.exit(problems.length ? 1 : 0);
