// The seabed height field and its backscatter (equations in worldgen.h, keys in docs/sim/world.md).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "geo/rotation.h"
#include "sim/worldgen/geotiff.h"
#include "sim/worldgen/worldgen.h"

namespace auvkit::sim {
namespace {

constexpr double kPi = std::numbers::pi;

struct Region {
  double min_n = -std::numeric_limits<double>::infinity(), min_e = -std::numeric_limits<double>::infinity();
  double max_n = std::numeric_limits<double>::infinity(), max_e = std::numeric_limits<double>::infinity();
  bool contains(double n, double e) const { return n >= min_n && n <= max_n && e >= min_e && e <= max_e; }
  // Distance inside the region's border (negative outside).
  double inset(double n, double e) const { return std::min({n - min_n, max_n - n, e - min_e, max_e - e}); }
};

std::vector<double> pair_or(Config& c, const std::string& key, std::vector<double> fallback) {
  auto v = c.numbers(key, fallback);
  if (v.size() != 2) c.fail(key, "must be an array of 2 numbers [north, east]");
  return v;
}

// "region": {"min_m": [n, e], "max_m": [n, e]}; absent = everywhere.
Region read_region(Config& c, const Seabed& grid) {
  Region r;
  auto rc = c.optional_child("region");
  if (!rc) return r;
  const double n1 = grid.origin_north_m + grid.cell_m * (grid.columns - 1);
  const double e1 = grid.origin_east_m + grid.cell_m * (grid.rows - 1);
  const auto lo = pair_or(*rc, "min_m", {grid.origin_north_m, grid.origin_east_m});
  const auto hi = pair_or(*rc, "max_m", {n1, e1});
  if (lo[0] > hi[0] || lo[1] > hi[1]) rc->fail("max_m", "must be >= min_m in both north and east");
  rc->finish();
  r.min_n = lo[0];
  r.min_e = lo[1];
  r.max_n = hi[0];
  r.max_e = hi[1];
  return r;
}

// One object or an array of objects under `key`.
std::vector<Config> one_or_many(Config& c, const std::string& key) {
  const auto* raw = c.has(key) ? &(*c.raw(key)) : nullptr;
  if (raw && raw->is_object()) return {Config(*raw, c.file(), c.path().empty() ? key : c.path() + "." + key)};
  return c.children(key);
}

// Lattice value noise on [-1, 1]: uniform values at the corners of a square lattice of spacing
// `spacing_m` covering the grid, interpolated with smoothstep weights.
class ValueNoise {
 public:
  ValueNoise(const Seabed& grid, double spacing_m, Rng& rng) : grid_(grid), spacing_m_(spacing_m) {
    nx_ = static_cast<std::size_t>(std::ceil(grid.cell_m * (grid.columns - 1) / spacing_m)) + 2;
    ny_ = static_cast<std::size_t>(std::ceil(grid.cell_m * (grid.rows - 1) / spacing_m)) + 2;
    values_.resize(nx_ * ny_);
    for (auto& v : values_) v = rng.uniform(-1.0, 1.0);
  }
  double at(std::size_t row, std::size_t col) const {
    const double fx = grid_.cell_m * col / spacing_m_, fy = grid_.cell_m * row / spacing_m_;
    const auto ix = static_cast<std::size_t>(fx), iy = static_cast<std::size_t>(fy);
    const double tx = smooth(fx - ix), ty = smooth(fy - iy);
    auto v = [&](std::size_t x, std::size_t y) { return values_[std::min(y, ny_ - 1) * nx_ + std::min(x, nx_ - 1)]; };
    const double a = v(ix, iy) * (1 - tx) + v(ix + 1, iy) * tx;
    const double b = v(ix, iy + 1) * (1 - tx) + v(ix + 1, iy + 1) * tx;
    return a * (1 - ty) + b * ty;
  }

 private:
  static double smooth(double t) { return t * t * (3 - 2 * t); }
  const Seabed& grid_;
  double spacing_m_;
  std::size_t nx_ = 0, ny_ = 0;
  std::vector<double> values_;
};

// A Gaussian-profile line: ridge (height > 0 raises the seabed) or trench.
void add_lines(Config& c, const std::string& key, double sign, Seabed& s, std::vector<double>& depth) {
  for (auto& lc : c.children(key)) {
    const auto p = pair_or(lc, "position_m", {0.0, 0.0});
    const double dir = geo::deg_to_rad(lc.number("direction_deg", 0.0));
    const double h = lc.number(sign < 0 ? "height_m" : "depth_m", {.min = 0.0});
    const double w = lc.number("width_m", {.min = 0.0, .min_exclusive = true});
    const double half_length = lc.number("length_m", std::numeric_limits<double>::infinity(),
                                         {.min = 0.0, .min_exclusive = true}) / 2;
    lc.finish();
    const double un = std::cos(dir), ue = std::sin(dir);
    for (std::size_t r = 0; r < s.rows; ++r) {
      for (std::size_t col = 0; col < s.columns; ++col) {
        const double dn = s.origin_north_m + col * s.cell_m - p[0], de = s.origin_east_m + r * s.cell_m - p[1];
        const double along = dn * un + de * ue;
        const double clamped = std::clamp(along, -half_length, half_length);
        const double qn = dn - clamped * un, qe = de - clamped * ue;
        const double d2 = qn * qn + qe * qe;
        depth[s.index(r, col)] += sign * h * std::exp(-d2 / (2 * w * w));
      }
    }
  }
}

}  // namespace

Seabed build_seabed(Config& c, uint64_t seed, const std::filesystem::path& scenario_dir) {
  Seabed s;
  Rng rng = Rng::stream(seed, "world/seabed");
  std::vector<double> depth;
  if (auto gc = c.optional_child("geotiff")) {
    GeoTiffPlacement place;
    const std::string file = gc->string("file");
    const auto origin = pair_or(*gc, "origin_xy_m", {0.0, 0.0});
    place.origin_x_m = origin[0];
    place.origin_y_m = origin[1];
    place.values_are_depth = gc->choice("values", "elevation", {"elevation", "depth"}) == "depth";
    gc->finish();
    const auto path = std::filesystem::path(file).is_absolute() ? std::filesystem::path(file) : scenario_dir / file;
    s = read_geotiff_seabed(path.string(), place);
    depth.assign(s.depth_m.begin(), s.depth_m.end());
  } else {
    const auto extent = pair_or(c, "extent_m", {200.0, 200.0});
    if (extent[0] <= 0 || extent[1] <= 0) c.fail("extent_m", "must be > 0 in both directions");
    s.cell_m = c.number("cell_m", 1.0, {.min = 0.0, .min_exclusive = true});
    const auto origin = pair_or(c, "origin_m", {-extent[0] / 2, -extent[1] / 2});
    s.origin_north_m = origin[0];
    s.origin_east_m = origin[1];
    s.columns = static_cast<std::size_t>(std::floor(extent[0] / s.cell_m + 1e-9)) + 1;
    s.rows = static_cast<std::size_t>(std::floor(extent[1] / s.cell_m + 1e-9)) + 1;
    if (static_cast<double>(s.rows) * static_cast<double>(s.columns) > 1e8) {
      c.fail("cell_m", "the grid would have more than 1e8 nodes; use a larger cell or a smaller extent");
    }
    const double base = c.number("depth_m", 30.0, {.min = 0.0, .min_exclusive = true});
    const auto gradient = pair_or(c, "gradient", {0.0, 0.0});
    depth.resize(s.rows * s.columns);
    for (std::size_t r = 0; r < s.rows; ++r) {
      for (std::size_t col = 0; col < s.columns; ++col) {
        const double n = s.origin_north_m + col * s.cell_m, e = s.origin_east_m + r * s.cell_m;
        depth[s.index(r, col)] = base + gradient[0] * n + gradient[1] * e;
      }
    }
  }
  add_lines(c, "ridges", -1.0, s, depth);
  add_lines(c, "trenches", +1.0, s, depth);

  // Ripples: d -= (H / 2) sin(2 pi (k . p) / lambda + phase), k across the crests; faded in over one
  // wavelength from the region's border. Backscatter gets (1 + contrast cos(...)): brighter on one flank.
  std::vector<double> ripple_phase(depth.size(), std::nan(""));
  for (auto& rc : one_or_many(c, "ripples")) {
    const double lambda = rc.number("wavelength_m", {.min = 0.0, .min_exclusive = true});
    // Sampled at the nodes, a ripple shorter than four cells aliases into a false, longer pattern (below
    // two it is not even resolved): refuse it rather than simulate a seabed nobody asked for.
    if (lambda < 4.0 * s.cell_m) {
      char what[160];
      std::snprintf(what, sizeof what, "ripples of %g m need cell_m <= %g (four nodes per wavelength); the grid has %g m",
                    lambda, lambda / 4.0, s.cell_m);
      rc.fail("wavelength_m", what);
    }
    const double h = rc.number("height_m", {.min = 0.0});
    const double crest = geo::deg_to_rad(rc.number("crest_direction_deg", 0.0));
    const double phase = geo::deg_to_rad(rc.number("phase_deg", 0.0));
    const Region region = read_region(rc, s);
    rc.finish();
    const double kn = -std::sin(crest), ke = std::cos(crest);
    for (std::size_t r = 0; r < s.rows; ++r) {
      for (std::size_t col = 0; col < s.columns; ++col) {
        const double n = s.origin_north_m + col * s.cell_m, e = s.origin_east_m + r * s.cell_m;
        if (!region.contains(n, e)) continue;
        const double fade = std::clamp(region.inset(n, e) / lambda, 0.0, 1.0);
        const double arg = 2 * kPi * (kn * n + ke * e) / lambda + phase;
        depth[s.index(r, col)] -= fade * h / 2 * std::sin(arg);
        ripple_phase[s.index(r, col)] = arg;
      }
    }
  }

  // Roughness: a [-1, 1] value-noise octave sum, 0.5^o weights normalised so the peak is +-amplitude.
  if (auto rc = c.optional_child("roughness")) {
    const double amplitude = rc->number("amplitude_m", {.min = 0.0});
    const double wavelength = rc->number("wavelength_m", 20.0, {.min = 0.0, .min_exclusive = true});
    const auto octaves = rc->integer("octaves", 4, {.min = 1, .max = 10});
    rc->finish();
    double norm = 0.0;
    for (int o = 0; o < octaves; ++o) norm += std::pow(0.5, o);
    for (int o = 0; o < octaves; ++o) {
      const ValueNoise noise(s, wavelength / std::pow(2.0, o), rng);
      const double w = amplitude * std::pow(0.5, o) / norm;
      for (std::size_t r = 0; r < s.rows; ++r) {
        for (std::size_t col = 0; col < s.columns; ++col) depth[s.index(r, col)] += w * noise.at(r, col);
      }
    }
  }

  // Sediment classes: patches of value noise cut at its quantiles, so the classes cover the requested
  // fractions of the grid.
  SedimentReflectivity refl;
  std::vector<uint8_t> sediment(depth.size(), 1);  // 0 mud, 1 sand, 2 gravel, 3 rock
  double ripple_contrast = 0.3;
  if (auto sc = c.optional_child("sediment")) {
    const std::vector<std::string> kNames = {"mud", "sand", "gravel", "rock"};
    const std::string fill = sc->choice("type", "sand", kNames);
    const auto fill_class = static_cast<uint8_t>(std::find(kNames.begin(), kNames.end(), fill) - kNames.begin());
    std::fill(sediment.begin(), sediment.end(), fill_class);
    if (auto rc = sc->optional_child("reflectivity")) {
      refl.mud = rc->number("mud", refl.mud, {.min = 0.0, .max = 1.0});
      refl.sand = rc->number("sand", refl.sand, {.min = 0.0, .max = 1.0});
      refl.gravel = rc->number("gravel", refl.gravel, {.min = 0.0, .max = 1.0});
      refl.rock = rc->number("rock", refl.rock, {.min = 0.0, .max = 1.0});
      rc->finish();
    }
    ripple_contrast = sc->number("ripple_contrast", ripple_contrast, {.min = 0.0, .max = 1.0});
    const double patch = sc->number("patch_size_m", 30.0, {.min = 0.0, .min_exclusive = true});
    if (auto fc = sc->optional_child("fractions")) {
      std::array<double, 4> fractions{};
      double total = 0.0;
      for (std::size_t k = 0; k < 4; ++k) total += fractions[k] = fc->number(kNames[k], 0.0, {.min = 0.0});
      fc->finish();
      if (total <= 0.0) sc->fail("fractions", "must have at least one fraction > 0");
      const ValueNoise coarse(s, patch, rng), fine(s, patch / 3, rng);
      std::vector<double> field(depth.size());
      for (std::size_t r = 0; r < s.rows; ++r) {
        for (std::size_t col = 0; col < s.columns; ++col) {
          field[s.index(r, col)] = coarse.at(r, col) + 0.35 * fine.at(r, col);
        }
      }
      std::vector<double> sorted = field;
      std::sort(sorted.begin(), sorted.end());
      std::array<double, 4> upper{};
      double cumulative = 0.0;
      for (std::size_t k = 0; k < 4; ++k) {
        cumulative += fractions[k] / total;
        const auto i = std::min(sorted.size() - 1, static_cast<std::size_t>(cumulative * sorted.size()));
        upper[k] = k == 3 ? std::numeric_limits<double>::infinity() : sorted[i];
      }
      for (std::size_t i = 0; i < field.size(); ++i) {
        uint8_t k = 0;
        while (k < 3 && (fractions[k] == 0.0 || field[i] >= upper[k])) ++k;
        // Skip empty classes at the top as well: fall back to the last class with a fraction.
        while (k > 0 && fractions[k] == 0.0) --k;
        sediment[i] = k;
      }
    }
    sc->finish();
  }

  // Rocks: Gaussian bumps, sigma = radius / 2, height = radius * uniform(height_ratio); rock backscatter
  // where the bump is more than a fifth of its height.
  for (auto& rc : one_or_many(c, "rocks")) {
    const auto count = rc.integer("count", 10, {.min = 0, .max = 1e6});
    const auto radius = pair_or(rc, "radius_m", {0.3, 1.0});
    const auto ratio = pair_or(rc, "height_ratio", {0.4, 0.8});
    if (radius[0] <= 0 || radius[1] < radius[0]) rc.fail("radius_m", "must be [min, max] with 0 < min <= max");
    if (ratio[0] < 0 || ratio[1] < ratio[0]) rc.fail("height_ratio", "must be [min, max] with 0 <= min <= max");
    Region region = read_region(rc, s);
    rc.finish();
    region.min_n = std::max(region.min_n, s.origin_north_m);
    region.min_e = std::max(region.min_e, s.origin_east_m);
    region.max_n = std::min(region.max_n, s.origin_north_m + s.cell_m * (s.columns - 1));
    region.max_e = std::min(region.max_e, s.origin_east_m + s.cell_m * (s.rows - 1));
    for (int64_t i = 0; i < count; ++i) {
      const double cn = rng.uniform(region.min_n, region.max_n), ce = rng.uniform(region.min_e, region.max_e);
      const double rr = rng.uniform(radius[0], radius[1]);
      const double h = rr * rng.uniform(ratio[0], ratio[1]);
      const double sigma = rr / 2;
      const double reach = 3 * sigma;
      const auto c0 = static_cast<std::ptrdiff_t>(std::floor((cn - reach - s.origin_north_m) / s.cell_m));
      const auto r0 = static_cast<std::ptrdiff_t>(std::floor((ce - reach - s.origin_east_m) / s.cell_m));
      const auto c1 = static_cast<std::ptrdiff_t>(std::ceil((cn + reach - s.origin_north_m) / s.cell_m));
      const auto r1 = static_cast<std::ptrdiff_t>(std::ceil((ce + reach - s.origin_east_m) / s.cell_m));
      for (auto r = std::max<std::ptrdiff_t>(r0, 0); r <= std::min<std::ptrdiff_t>(r1, s.rows - 1); ++r) {
        for (auto col = std::max<std::ptrdiff_t>(c0, 0); col <= std::min<std::ptrdiff_t>(c1, s.columns - 1); ++col) {
          const double dn = s.origin_north_m + col * s.cell_m - cn, de = s.origin_east_m + r * s.cell_m - ce;
          const double bump = h * std::exp(-(dn * dn + de * de) / (2 * sigma * sigma));
          depth[s.index(r, col)] -= bump;
          if (bump > 0.2 * h) sediment[s.index(r, col)] = 3;
        }
      }
    }
  }

  s.depth_m.assign(depth.begin(), depth.end());
  s.backscatter.resize(depth.size());
  const double by_class[4] = {refl.mud, refl.sand, refl.gravel, refl.rock};
  for (std::size_t i = 0; i < depth.size(); ++i) {
    double b = by_class[sediment[i]];
    if (!std::isnan(ripple_phase[i]) && sediment[i] != 3) b *= 1 + ripple_contrast * std::cos(ripple_phase[i]);
    s.backscatter[i] = static_cast<float>(std::clamp(b, 0.0, 1.0));
  }
  if (*std::min_element(s.depth_m.begin(), s.depth_m.end()) <= 0.0f) {
    c.fail("depth_m", "the seabed reaches the surface (depth <= 0 somewhere): raise depth_m or lower the features");
  }
  c.finish();
  return s;
}

}  // namespace auvkit::sim
