#!/usr/bin/env bash
# The main job on the bundled sample data: decode a real survey logger's navigation and single-beam depth
# logs (data-samples/nav, CIDCO Hydroblock) into one .auv, check it, and show what it holds; then simulate
# two minutes of a side-scan survey with ground truth (data-samples/scenarios), decode its native XTF copy,
# detect and track its objects (quicklook PNGs and GeoJSON in out/demo), and measure the survey plan's coverage of a ship's stern against the true structure;
# then grid a simulated multibeam survey (BAG, GeoTIFF, hillshade), score it against the true seabed, run the
# MAUV world model over it, and mosaic the simulated side-scan.
#   scripts/demo.sh [BUILD_DIR]      (make demo runs it after building)
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
bin=$build/bin
out=out/demo
mkdir -p "$out"

step() { printf '\n== %s\n$ %s\n' "$1" "$2"; }

step "decode the native logs into one .auv (format found from the content)" \
     "sonar-decode data-samples/nav/*.txt -o $out/survey.auv"
"$bin/sonar-decode" data-samples/nav/*.txt -o "$out/survey.auv"

step "what the file holds" "auvlog info $out/survey.auv"
"$bin/auvlog" info "$out/survey.auv"

step "every record and CRC checked, the index against the content" "auvlog verify $out/survey.auv"
"$bin/auvlog" verify "$out/survey.auv"

step "one minute of the fixes, cut by time through the index" \
     "auvlog cat $out/survey.auv --topic /nav/fix --start +60s --end +120s | auvlog info"
"$bin/auvlog" cat "$out/survey.auv" --topic /nav/fix --start +60s --end +120s -q | "$bin/auvlog" info

step "the depths as CSV, decoded with the schema inside the file" \
     "auvlog export $out/survey.auv --topic '^/sonar/profile/' --format csv | head -4"
"$bin/auvlog" export "$out/survey.auv" --topic '^/sonar/profile/' --format csv | head -4

step "the mission origin, and who wrote the file with what (metadata records)" \
     "auvlog info --metadata $out/survey.auv | sed -n '/^metadata/,\$p'"
"$bin/auvlog" info --metadata "$out/survey.auv" | sed -n '/^metadata/,$p'

step "simulate 2 minutes of a side-scan survey over objects, with ground truth and a native XTF copy" \
     "auv-sim data-samples/scenarios/lawnmower_sidescan.json --duration 120 --xtf $out/sim_sss.xtf -o $out/sim.auv"
"$bin/auv-sim" data-samples/scenarios/lawnmower_sidescan.json --duration 120 --xtf "$out/sim_sss.xtf" -o "$out/sim.auv"
"$bin/auvlog" info "$out/sim.auv" | sed -n '/^channels/,/^metadata/p'

step "the XTF back through the decoder (format found from the content)" \
     "sonar-decode $out/sim_sss.xtf --set xtf.sensor=sss -o $out/sim_sss.auv"
"$bin/sonar-decode" "$out/sim_sss.xtf" --set xtf.sensor=sss -o "$out/sim_sss.auv"

step "detect objects in the simulated side-scan (threshold detector and the shipped cascade), then track them" \
     "detect $out/sim.auv --nav-topics '^/truth/pose\$' --sss both --cascade data-samples/models/sss_cascade.txt | track -o $out/sim_tracked.auv"
"$bin/detect" "$out/sim.auv" --nav-topics '^/truth/pose$' --sss both --cascade data-samples/models/sss_cascade.txt \
  --snapshots "$out" --snapshot-max 4 | "$bin/track" -o "$out/sim_tracked.auv"

step "the cascade's detections against the objects whose shadow the sonar saw" \
     "auv-eval detections $out/sim_tracked.auv --topic '/cascade\$' --seen '^/truth/seen/sonar/sss/' --seen-require-shadow --merge 3 --radius 3"
"$bin/auv-eval" detections "$out/sim_tracked.auv" --topic '/cascade$' --seen '^/truth/seen/sonar/sss/' \
  --seen-require-shadow --merge 3 --radius 3 --per-class=false | grep -E 'detection\.(truths|detections|true_pos|false_pos|recall)'

step "detections and tracks for a GIS (GeoJSON, WGS84)" \
     "auvlog export --format geojson --topic '/cascade\$|^/track\$' $out/sim_tracked.auv -o $out/objects.geojson"
"$bin/auvlog" export --format geojson --topic '/cascade$|^/track$' "$out/sim_tracked.auv" -o "$out/objects.geojson"

step "how much of a ship's stern an identification box sees (independent ray-cast check against /truth/mesh)" \
     "auv-sim data-samples/scenarios/stern_box.json --duration 1 -o $out/stern.auv && auv-eval coverage $out/stern.auv --topic /plan/mission ..."
"$bin/auv-sim" data-samples/scenarios/stern_box.json --duration 1 -q -o "$out/stern.auv"
"$bin/auv-eval" coverage "$out/stern.auv" --topic /plan/mission --leg-spacing 2 --max-range 60 --hfov-deg 90 \
  --vfov-deg 15 --sensor-yaw-deg 90 --sensor-pitch-deg -5 --samples 5000

step "simulate a 5-minute multibeam survey over a ridge, a trench and a wreck, with the true seabed" \
     "auv-sim data-samples/scenarios/multibeam_survey.json -o $out/mbes.auv"
"$bin/auv-sim" data-samples/scenarios/multibeam_survey.json -q -o "$out/mbes.auv"

step "grid its soundings with CUBE: a BAG with the hypothesis layers, a GeoTIFF and a hillshade (UTM)" \
     "map-export grid $out/mbes.auv --resolution 1 -o $out/mbes.bag --also $out/mbes.tif --also $out/mbes_hillshade.png"
"$bin/map-export" grid "$out/mbes.auv" --resolution 1 -o "$out/mbes.bag" --also "$out/mbes.tif" \
  --also "$out/mbes_hillshade.png" --vertical-exaggeration 3
gdalinfo "$out/mbes.bag" | grep -E '^Driver|^Size is|ID\["EPSG",326'

step "the same grid in the world frame, scored against the true seabed (objects left out; positioned from the vehicle's own navigation, so its error and over-confidence are the navigation's: docs/map/results.md)" \
     "map-export grid $out/mbes.auv --crs local --resolution 1 -o $out/mbes_map.auv && auv-eval grid $out/mbes_map.auv $out/mbes.auv --topic /map/bathymetry --exclude-objects 2"
"$bin/map-export" grid "$out/mbes.auv" --crs local --resolution 1 -q -o "$out/mbes_map.auv"
"$bin/auv-eval" grid "$out/mbes_map.auv" "$out/mbes.auv" --topic /map/bathymetry --exclude-objects 2

step "the MAUV world model over the same survey: confidence-based depth map kept in quadtrees, with the plan's clearance" \
     "map-export world $out/mbes.auv -o $out/world.tif --also $out/world_confidence.png --quicklook confidence --json"
"$bin/map-export" world "$out/mbes.auv" -o "$out/world.tif" --also "$out/world_confidence.png" --quicklook confidence \
  --json | tr ',' '\n' | grep -E '"(soundings|readings_applied|local_map_recentres|quadtree_bytes|log_p_clear|emergency_cells)"'

step "a side-scan mosaic of the simulated survey (grazing-angle priority), as GeoTIFF and a grey quicklook" \
     "map-export mosaic $out/sim.auv --nav-topic '^/truth/pose\$' -o $out/sss_mosaic.tif --also $out/sss_mosaic.png --quicklook intensity"
"$bin/map-export" mosaic "$out/sim.auv" --nav-topic '^/truth/pose$' --georef compute -o "$out/sss_mosaic.tif" \
  --also "$out/sss_mosaic.png" --quicklook intensity

step "the vehicle's track from its own navigation: DVL dead reckoning fused with depth, attitude and USBL fixes in a pose graph" \
     "slam-batch mission $out/sim.auv -o $out/sim_slam.auv && auv-eval trajectory $out/sim_slam.auv --topic /nav/pose (then /nav/dead_reckoning)"
"$bin/slam-batch" mission "$out/sim.auv" -o "$out/sim_slam.auv" --tum "$out/sim_slam.tum"
"$bin/auv-eval" trajectory "$out/sim_slam.auv" --topic /nav/pose | grep -E '^ate\.(translation\.rmse|horizontal\.rmse|vertical\.rmse)'
"$bin/auv-eval" trajectory "$out/sim_slam.auv" --topic /nav/dead_reckoning | grep -E '^ate\.(translation\.rmse|horizontal\.rmse|vertical\.rmse)'

printf '\nDemo output in %s/.\n' "$out"
