#include "voxmesh/templates/knee_phantom.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <string>
#include <type_traits>
#include <variant>

#include "voxmesh/templates/cartilage.h"
#include "voxmesh/templates/parameters.h"

namespace voxmesh::templates {

namespace {

namespace fs = std::filesystem;

Status bad_option(const std::string& m) { return Status::error(ErrorCode::kInvalidArgument, m); }

enum class Role { kFemur, kTibia, kFemoralCartilage, kTibialCartilage, kMeniscus, kOther };

Role role_of(const Template& t) {
  const std::string type = template_type_name(t.params);
  if (type == "femur") return Role::kFemur;
  if (type == "tibia") return Role::kTibia;
  if (type == "femoral_cartilage") return Role::kFemoralCartilage;
  if (type == "tibial_cartilage") return Role::kTibialCartilage;
  if (type == "meniscus") return Role::kMeniscus;
  return Role::kOther;
}

Result<std::vector<Template>> load_knee(const std::string& path) {
  std::error_code ec;
  fs::path p(path);
  if (fs::is_directory(p, ec)) p /= "default_right_knee.json";
  return read_templates(p.string());
}

bool box_contains(const Box& b, const Eigen::Vector3d& p) {
  return (p.array() >= b.lo.array()).all() && (p.array() <= b.hi.array()).all();
}

Box box_union(const Box& a, const Box& b) { return {a.lo.cwiseMin(b.lo), a.hi.cwiseMax(b.hi)}; }

Box empty_box() {
  const double inf = std::numeric_limits<double>::infinity();
  return {Eigen::Vector3d::Constant(inf), Eigen::Vector3d::Constant(-inf)};
}

// The solids of some templates with their boxes: inside tests culled by the box first.
struct Solids {
  std::vector<std::unique_ptr<Shape>> shapes;
  std::vector<Box> boxes;
  explicit Solids(const std::vector<const Template*>& ts) {
    for (const Template* t : ts) {
      shapes.push_back(make_shape(*t));
      boxes.push_back(shapes.back()->bounds());
    }
  }
  bool empty() const { return shapes.empty(); }
  bool inside(const Eigen::Vector3d& p) const {
    for (std::size_t i = 0; i < shapes.size(); ++i) {
      if (box_contains(boxes[i], p) && shapes[i]->inside(p)) return true;
    }
    return false;
  }
  Box bounds() const {
    Box b = empty_box();
    for (const Box& x : boxes) b = box_union(b, x);
    return b;
  }
};

// The frame of a template whose parameters have one (`frame` member), else null.
template <class P, class = void>
struct HasFrame : std::false_type {};
template <class P>
struct HasFrame<P, std::void_t<decltype(std::declval<const P&>().frame)>> : std::true_type {};

const Frame* frame_of(const Template& t) {
  return std::visit(
      [](const auto& p) -> const Frame* {
        if constexpr (HasFrame<std::decay_t<decltype(p)>>::value) {
          return &p.frame;
        } else {
          return nullptr;
        }
      },
      t.params);
}

// ---- step 1: perturbation -------------------------------------------------------------

bool is_angle_key(const std::string& key) { return key.find("deg") != std::string::npos; }

// One draw of t's shape parameters at `scale` x the ranges: the perturbed template, or
// the refusal of set_shape_parameters (an invalid shape). The draws go into `changes`.
Status draw_parameters(Template* t, const KneePhantomOptions& o, double scale, std::mt19937_64& rng,
                       nlohmann::json* changes) {
  const std::vector<ShapeParameter> params = shape_parameters(*t);
  std::vector<double> values(params.size());
  *changes = nlohmann::json::array();
  for (std::size_t i = 0; i < params.size(); ++i) {
    const ShapeParameter& p = params[i];
    const double u = rng_uniform(rng, -1, 1);
    const double v = is_angle_key(p.key) ? p.value + scale * o.angle_deg * u
                                         : p.value * (1 + scale * o.length_fraction * u);
    values[i] = std::clamp(v, p.lower, p.upper);
    changes->push_back({{"key", p.key}, {"default", p.value}, {"value", values[i]}});
  }
  return set_shape_parameters(t, values);
}

// A cartilage keeps a copy of its bone (cartilage.h): after the bone was perturbed the
// copy must be the perturbed bone, or the bone-cartilage interface would open or overlap.
// The bone is the knee's template of the bone's type named like the cartilage's bone file
// (template names are file stems), else the knee's only bone of that type.
template <class BoneParams>
const BoneParams* find_bone(const std::vector<Template>& knee, const std::string& bone_file) {
  const std::string stem = fs::path(bone_file).stem().string();
  const BoneParams* only = nullptr;
  int count = 0;
  for (const auto& t : knee) {
    if (const auto* b = std::get_if<BoneParams>(&t.params)) {
      if (t.name == stem) return b;
      only = b;
      ++count;
    }
  }
  return count == 1 ? only : nullptr;
}

void sync_cartilage_bones(std::vector<Template>* knee) {
  for (auto& t : *knee) {
    if (auto* c = std::get_if<FemoralCartilageParams>(&t.params)) {
      if (const auto* b = find_bone<FemurParams>(*knee, c->bone_file)) c->bone = *b;
    } else if (auto* c = std::get_if<TibialCartilageParams>(&t.params)) {
      if (const auto* b = find_bone<TibiaParams>(*knee, c->bone_file)) c->bone = *b;
    }
  }
}

// Perturbs a group in place: a template, or a bone with its cartilages (whose copies of
// the bone follow the drawn bone before their own draws, so that they are validated on
// the perturbed bone). 20 attempts, the ranges halved after every 5 refusals; after that
// the group keeps its defaults. Records the draws.
void perturb_group(std::vector<Template>* knee, const std::vector<std::size_t>& group,
                   const KneePhantomOptions& o, std::mt19937_64& rng, nlohmann::json* record) {
  for (int attempt = 0; attempt < 20; ++attempt) {
    const double scale = std::ldexp(1.0, -(attempt / 5));
    std::vector<Template> candidates;
    std::vector<nlohmann::json> changes;
    bool ok = true;
    for (std::size_t i : group) {
      candidates.push_back((*knee)[i]);
      if (candidates.size() > 1) {
        // The cartilages after their bone: the bone copy is the drawn bone.
        std::vector<Template> pair = {candidates.front(), candidates.back()};
        sync_cartilage_bones(&pair);
        candidates.back() = pair.back();
      }
      changes.emplace_back();
      if (!draw_parameters(&candidates.back(), o, scale, rng, &changes.back())) {
        ok = false;
        break;
      }
    }
    if (!ok) continue;
    for (std::size_t g = 0; g < group.size(); ++g) {
      (*knee)[group[g]] = std::move(candidates[g]);
      record->push_back({{"name", (*knee)[group[g]].name},
                         {"attempts", attempt + 1},
                         {"range_scale", scale},
                         {"parameters", changes[g]}});
    }
    return;
  }
  for (std::size_t i : group) {
    record->push_back({{"name", (*knee)[i].name}, {"attempts", 20}, {"kept_defaults", true}});
  }
}

// The perturbation groups in file order: each bone with the cartilages that name it
// (listed at the bone's position), every other template alone.
std::vector<std::vector<std::size_t>> perturbation_groups(const std::vector<Template>& knee) {
  std::vector<std::vector<std::size_t>> groups;
  std::vector<bool> done(knee.size(), false);
  auto bone_of = [&](const Template& t) -> std::string {
    if (const auto* c = std::get_if<FemoralCartilageParams>(&t.params)) {
      return fs::path(c->bone_file).stem().string();
    }
    if (const auto* c = std::get_if<TibialCartilageParams>(&t.params)) {
      return fs::path(c->bone_file).stem().string();
    }
    return "";
  };
  for (std::size_t i = 0; i < knee.size(); ++i) {
    if (done[i]) continue;
    const Role r = role_of(knee[i]);
    if (r == Role::kFemoralCartilage || r == Role::kTibialCartilage) {
      // Its bone comes later or is absent: the group is formed there, or alone.
      bool bone_later = false;
      for (std::size_t j = i + 1; j < knee.size(); ++j)
        bone_later |= knee[j].name == bone_of(knee[i]);
      if (bone_later) continue;
      groups.push_back({i});
      done[i] = true;
      continue;
    }
    std::vector<std::size_t> g = {i};
    done[i] = true;
    if (r == Role::kFemur || r == Role::kTibia) {
      for (std::size_t j = 0; j < knee.size(); ++j) {
        if (!done[j] && bone_of(knee[j]) == knee[i].name) {
          g.push_back(j);
          done[j] = true;
        }
      }
    }
    groups.push_back(g);
  }
  return groups;
}

// ---- step 2: seating ------------------------------------------------------------------

struct AxisFrame {
  Eigen::Vector3d e1, e2, a;  // orthonormal, a = proximal
};

AxisFrame axis_frame(const Eigen::Vector3d& a) {
  AxisFrame f;
  f.a = a.normalized();
  const Eigen::Vector3d seed =
      std::abs(f.a.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  f.e1 = (seed - seed.dot(f.a) * f.a).normalized();
  f.e2 = f.a.cross(f.e1);
  return f;
}

// The box's extent in the frame's coordinates (e1, e2, a).
Box frame_extent(const Box& b, const AxisFrame& f) {
  Box r = empty_box();
  for (int c = 0; c < 8; ++c) {
    const Eigen::Vector3d p((c & 1) ? b.hi.x() : b.lo.x(), (c & 2) ? b.hi.y() : b.lo.y(),
                            (c & 4) ? b.hi.z() : b.lo.z());
    const Eigen::Vector3d q(p.dot(f.e1), p.dot(f.e2), p.dot(f.a));
    r.lo = r.lo.cwiseMin(q);
    r.hi = r.hi.cwiseMax(q);
  }
  return r;
}

constexpr double kSeatStep = 0.25;       // mm, below the thinnest solid (cartilage >= 1 mm)
constexpr double kSeatWindow = 30;       // mm: columns further apart do not constrain
constexpr double kSeatTolerance = 1e-5;  // mm, bisection

// Bisection between an outside parameter and an inside one along base + t a.
double bisect(const Solids& s, const Eigen::Vector3d& base, const Eigen::Vector3d& a, double out,
              double in) {
  while (std::abs(in - out) > kSeatTolerance) {
    const double mid = 0.5 * (in + out);
    if (s.inside(base + mid * a)) {
      in = mid;
    } else {
      out = mid;
    }
  }
  return in;
}

// Lowest point of s on the line in [t0, t1] (scanning up), or NaN.
double lowest_on_line(const Solids& s, const Eigen::Vector3d& base, const Eigen::Vector3d& a,
                      double t0, double t1) {
  if (t0 > t1) return std::nan("");
  if (s.inside(base + t0 * a)) return t0;
  for (double t = t0 + kSeatStep, prev = t0;; prev = t, t += kSeatStep) {
    t = std::min(t, t1);
    if (s.inside(base + t * a)) return bisect(s, base, a, prev, t);
    if (t >= t1) return std::nan("");
  }
}

double highest_on_line(const Solids& s, const Eigen::Vector3d& base, const Eigen::Vector3d& a,
                       double t0, double t1) {
  if (t0 > t1) return std::nan("");
  if (s.inside(base + t1 * a)) return t1;
  for (double t = t1 - kSeatStep, prev = t1;; prev = t, t -= kSeatStep) {
    t = std::max(t, t0);
    if (s.inside(base + t * a)) return bisect(s, base, a, prev, t);
    if (t <= t0) return std::nan("");
  }
}

// The translation along a (mm) that puts `upper` gap above `lower` on every line (see the
// header); 0 when no line meets both.
double seat_shift(const Solids& upper, const Solids& lower, const AxisFrame& f, double gap,
                  double column) {
  const Box ue = frame_extent(upper.bounds(), f);
  const Box le = frame_extent(lower.bounds(), f);
  const double lo1 = std::max(ue.lo.x(), le.lo.x()), hi1 = std::min(ue.hi.x(), le.hi.x());
  const double lo2 = std::max(ue.lo.y(), le.lo.y()), hi2 = std::min(ue.hi.y(), le.hi.y());
  if (lo1 > hi1 || lo2 > hi2) return 0;
  const auto n1 = static_cast<std::int64_t>(std::floor((hi1 - lo1) / column)) + 1;
  const auto n2 = static_cast<std::int64_t>(std::floor((hi2 - lo2) / column)) + 1;
  const double none = -std::numeric_limits<double>::infinity();
  std::vector<double> need(static_cast<std::size_t>(n1 * n2), none);
  tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, n2), [&](const auto& range) {
    for (std::int64_t j = range.begin(); j < range.end(); ++j) {
      for (std::int64_t i = 0; i < n1; ++i) {
        const Eigen::Vector3d base = (lo1 + (i + 0.5) * (hi1 - lo1) / n1) * f.e1 +
                                     (lo2 + (j + 0.5) * (hi2 - lo2) / n2) * f.e2;
        const double top = highest_on_line(lower, base, f.a,
                                           std::max(le.lo.z(), ue.lo.z() - kSeatWindow), le.hi.z());
        if (std::isnan(top)) continue;
        const double bottom =
            lowest_on_line(upper, base, f.a, std::max(ue.lo.z(), top - kSeatWindow),
                           std::min(ue.hi.z(), top + kSeatWindow));
        if (std::isnan(bottom)) continue;
        need[static_cast<std::size_t>(j * n1 + i)] = top - bottom + gap;
      }
    }
  });
  const double shift = *std::max_element(need.begin(), need.end());
  return shift == none ? 0 : shift;
}

// Boundary samples of s: grid points (spacing h) of `region` inside s with a 6-neighbour
// outside (points on the region's border count only if a neighbour inside the region is
// outside).
std::vector<Eigen::Vector3d> shell_points(const Solids& s, const Box& region, double h) {
  std::array<std::int64_t, 3> n{};
  for (int i = 0; i < 3; ++i) {
    n[i] = std::max<std::int64_t>(
        1, static_cast<std::int64_t>(std::ceil((region.hi[i] - region.lo[i]) / h)) + 1);
  }
  if (region.lo.x() > region.hi.x() || region.lo.y() > region.hi.y() ||
      region.lo.z() > region.hi.z()) {
    return {};
  }
  auto point = [&](std::int64_t i, std::int64_t j, std::int64_t k) {
    return Eigen::Vector3d(region.lo.x() + double(i) * h, region.lo.y() + double(j) * h,
                           region.lo.z() + double(k) * h);
  };
  std::vector<char> in(static_cast<std::size_t>(n[0] * n[1] * n[2]), 0);
  tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, n[2]), [&](const auto& r) {
    for (std::int64_t k = r.begin(); k < r.end(); ++k) {
      for (std::int64_t j = 0; j < n[1]; ++j) {
        for (std::int64_t i = 0; i < n[0]; ++i) {
          in[static_cast<std::size_t>(i + n[0] * (j + n[1] * k))] = s.inside(point(i, j, k));
        }
      }
    }
  });
  auto at = [&](std::int64_t i, std::int64_t j, std::int64_t k) -> int {
    if (i < 0 || j < 0 || k < 0 || i >= n[0] || j >= n[1] || k >= n[2]) return -1;
    return in[static_cast<std::size_t>(i + n[0] * (j + n[1] * k))];
  };
  std::vector<Eigen::Vector3d> out;
  for (std::int64_t k = 0; k < n[2]; ++k) {
    for (std::int64_t j = 0; j < n[1]; ++j) {
      for (std::int64_t i = 0; i < n[0]; ++i) {
        if (at(i, j, k) != 1) continue;
        if (at(i - 1, j, k) == 0 || at(i + 1, j, k) == 0 || at(i, j - 1, k) == 0 ||
            at(i, j + 1, k) == 0 || at(i, j, k - 1) == 0 || at(i, j, k + 1) == 0) {
          out.push_back(point(i, j, k));
        }
      }
    }
  }
  return out;
}

bool any_inside(const std::vector<Eigen::Vector3d>& points, const Solids& s,
                const Eigen::Vector3d& shift) {
  std::atomic<bool> found{false};
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, points.size(), 1024), [&](const auto& r) {
    for (std::size_t i = r.begin(); i < r.end() && !found.load(std::memory_order_relaxed); ++i) {
      if (s.inside(points[i] + shift)) found = true;
    }
  });
  return found;
}

Box grown(const Box& b, double d) {
  return {b.lo - Eigen::Vector3d::Constant(d), b.hi + Eigen::Vector3d::Constant(d)};
}

Box intersection(const Box& a, const Box& b) { return {a.lo.cwiseMax(b.lo), a.hi.cwiseMin(b.hi)}; }

constexpr double kContactSample = 0.5;  // mm, shell sampling
constexpr double kContactStep = 0.1;    // mm, the descent
constexpr double kContactRange = 15;    // mm, the longest descent

// The seating shift: clear by the line rule (seat_shift), then moved back along -a in
// steps of 0.1 mm while the boundary samples (0.5 mm grid) of each solid stay outside the
// other, then `gap` added: contact up to the gap, where the line rule alone would keep a
// solid above anything that pokes up beside it (the eminence next to a meniscus horn).
double contact_shift(const Solids& upper, const Solids& lower, const AxisFrame& f, double gap,
                     double column) {
  const double clear = seat_shift(upper, lower, f, gap, column);
  const Box ub = upper.bounds(), lb = lower.bounds();
  const double reach = kContactRange + std::abs(clear) + 2;
  const std::vector<Eigen::Vector3d> us =
      shell_points(upper, intersection(ub, grown(lb, reach)), kContactSample);
  const std::vector<Eigen::Vector3d> ls =
      shell_points(lower, intersection(lb, grown(ub, reach)), kContactSample);
  auto overlap = [&](double s) {
    return any_inside(us, lower, s * f.a) || any_inside(ls, upper, -s * f.a);
  };
  double s = clear - gap;
  int steps = 0;
  if (overlap(s)) {
    // The line rule missed an overlap between its lines: up until clear.
    while (overlap(s) && steps++ < int(kContactRange / kContactStep)) s += kContactStep;
  } else {
    while (!overlap(s - kContactStep) && steps++ < int(kContactRange / kContactStep))
      s -= kContactStep;
  }
  return s + gap;
}

Template translated(const Template& t, const Eigen::Vector3d& d) {
  return transformed(t, Eigen::Affine3d(Eigen::Translation3d(d)));
}

// Seats the knee in place (header: seating rule); records the shifts.
void seat(std::vector<Template>* knee, double gap, double column, nlohmann::json* record) {
  std::vector<std::size_t> femur_group, tibia_group, menisci;
  Eigen::Vector3d axis = Eigen::Vector3d::Zero();
  bool tibia_axis = false;
  for (std::size_t i = 0; i < knee->size(); ++i) {
    const Template& t = (*knee)[i];
    switch (role_of(t)) {
      case Role::kFemur:
      case Role::kFemoralCartilage:
        femur_group.push_back(i);
        break;
      case Role::kTibia:
        if (const Frame* fr = frame_of(t); fr && !tibia_axis) {
          axis = fr->w;
          tibia_axis = true;
        }
        tibia_group.push_back(i);
        break;
      case Role::kTibialCartilage:
        tibia_group.push_back(i);
        break;
      case Role::kMeniscus:
        if (!tibia_axis) axis += std::get<MeniscusParams>(t.params).frame.w;
        menisci.push_back(i);
        break;
      case Role::kOther:
        break;
    }
  }
  if (axis.norm() < 1e-9) axis = Eigen::Vector3d::UnitZ();
  const AxisFrame f = axis_frame(axis);
  auto pointers = [&](const std::vector<std::size_t>& ids) {
    std::vector<const Template*> r;
    for (std::size_t i : ids) r.push_back(&(*knee)[i]);
    return r;
  };
  (*record)["axis"] = {f.a.x(), f.a.y(), f.a.z()};
  (*record)["gap_mm"] = gap;
  nlohmann::json shifts = nlohmann::json::array();
  if (!tibia_group.empty()) {
    const Solids lower(pointers(tibia_group));
    for (std::size_t m : menisci) {
      const Solids upper(pointers({m}));
      const double s = contact_shift(upper, lower, f, gap, column);
      (*knee)[m] = translated((*knee)[m], s * f.a);
      shifts.push_back({{"moved", {(*knee)[m].name}}, {"shift_mm", s}});
    }
  }
  if (!femur_group.empty()) {
    std::vector<std::size_t> lower_ids = tibia_group;
    lower_ids.insert(lower_ids.end(), menisci.begin(), menisci.end());
    if (!lower_ids.empty()) {
      const Solids lower(pointers(lower_ids));
      const Solids upper(pointers(femur_group));
      const double s = contact_shift(upper, lower, f, gap, column);
      nlohmann::json names = nlohmann::json::array();
      for (std::size_t i : femur_group) {
        (*knee)[i] = translated((*knee)[i], s * f.a);
        names.push_back((*knee)[i].name);
      }
      shifts.push_back({{"moved", names}, {"shift_mm", s}});
    }
  }
  (*record)["shifts"] = shifts;
}

// ---- step 3: pose ---------------------------------------------------------------------

struct PoseDraw {
  Eigen::Vector3d axis, direction;
  double angle_fraction = 0, length_fraction = 0;
};

PoseDraw draw_pose(std::mt19937_64& rng) {
  PoseDraw d;
  d.axis = rng_unit_vector(rng);
  d.angle_fraction = rng_uniform(rng);
  d.direction = rng_unit_vector(rng);
  d.length_fraction = rng_uniform(rng);
  return d;
}

nlohmann::json affine_json(const Eigen::Affine3d& a) {
  nlohmann::json m = nlohmann::json::array();
  for (int r = 0; r < 4; ++r) {
    nlohmann::json row = nlohmann::json::array();
    for (int c = 0; c < 4; ++c) row.push_back(a.matrix()(r, c));
    m.push_back(row);
  }
  return m;
}

Eigen::Vector3d centre(const Box& b) { return 0.5 * (b.lo + b.hi); }

nlohmann::json vec_json(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

// ---- step 5: voxelisation -------------------------------------------------------------

struct Voxelised {
  image::LabelImage image;
  std::vector<LabelPairOverlap> overlaps;
  std::int64_t overlap_voxels = 0;
};

Result<Voxelised> voxelise_deformed(const std::vector<Template>& posed, const Deformation& def,
                                    const KneePhantomOptions& o) {
  std::vector<const Template*> ptrs;
  for (const auto& t : posed) ptrs.push_back(&t);
  const Solids solids(ptrs);
  const Box b = solids.bounds();
  const double grow = def.displacement_bound() + o.margin_mm;
  const Eigen::Vector3d lo = b.lo - Eigen::Vector3d::Constant(grow);
  const Eigen::Vector3d hi = b.hi + Eigen::Vector3d::Constant(grow);
  std::array<std::int64_t, 3> size{};
  double total = 1;
  for (int i = 0; i < 3; ++i) {
    const double n = std::ceil((hi[i] - lo[i]) / o.voxel_mm) + 1;
    if (!std::isfinite(n)) return Status::error(ErrorCode::kInternal, "phantom bounds not finite");
    total *= n;
    size[i] = static_cast<std::int64_t>(std::min(n, 1e15));
  }
  if (total > static_cast<double>(o.max_voxels)) {
    return Status::error(ErrorCode::kTooLarge,
                         "knee phantom grid " + std::to_string(size[0]) + " x " +
                             std::to_string(size[1]) + " x " + std::to_string(size[2]) +
                             " voxels exceeds the limit of " + std::to_string(o.max_voxels) +
                             " voxels: use a larger --voxel");
  }
  auto geometry =
      image::ImageGeometry::axis_aligned(size, Eigen::Vector3d::Constant(o.voxel_mm), lo);
  if (!geometry) return geometry.status();
  Voxelised out;
  out.image = image::LabelImage(*geometry);
  const std::size_t n = solids.shapes.size();
  // Per slice: counts of samples inside shapes (i, j), i < j, so the sum is ordered.
  std::vector<std::vector<std::int64_t>> pair_counts(static_cast<std::size_t>(size[2]));
  std::vector<std::int64_t> multi(static_cast<std::size_t>(size[2]), 0);
  auto& labels = out.image.labels();
  const auto& g = out.image.geometry();
  tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, size[2]), [&](const auto& range) {
    std::vector<std::size_t> hits;
    for (std::int64_t k = range.begin(); k < range.end(); ++k) {
      auto& pc = pair_counts[static_cast<std::size_t>(k)];
      pc.assign(n * n, 0);
      for (std::int64_t j = 0; j < size[1]; ++j) {
        for (std::int64_t i = 0; i < size[0]; ++i) {
          const Eigen::Vector3d x =
              g.index_to_physical(Eigen::Vector3d(double(i), double(j), double(k)));
          const Eigen::Vector3d y = def.to_template(x);
          hits.clear();
          for (std::size_t s = 0; s < n; ++s) {
            if (box_contains(solids.boxes[s], y) && solids.shapes[s]->inside(y)) hits.push_back(s);
          }
          if (hits.empty()) continue;
          labels[static_cast<std::size_t>(out.image.flat_index(i, j, k))] = posed[hits[0]].label;
          if (hits.size() > 1) {
            ++multi[static_cast<std::size_t>(k)];
            for (std::size_t a = 0; a < hits.size(); ++a) {
              for (std::size_t c = a + 1; c < hits.size(); ++c) ++pc[hits[a] * n + hits[c]];
            }
          }
        }
      }
    }
  });
  std::map<std::pair<Label, Label>, std::int64_t> by_labels;
  for (std::int64_t k = 0; k < size[2]; ++k) {
    out.overlap_voxels += multi[static_cast<std::size_t>(k)];
    const auto& pc = pair_counts[static_cast<std::size_t>(k)];
    for (std::size_t a = 0; a < n; ++a) {
      for (std::size_t c = a + 1; c < n; ++c) {
        if (const auto v = pc[a * n + c]; v > 0) {
          const Label la = posed[a].label, lc = posed[c].label;
          by_labels[{std::min(la, lc), std::max(la, lc)}] += v;
        }
      }
    }
  }
  for (const auto& [pair, v] : by_labels) out.overlaps.push_back({pair.first, pair.second, v});
  return out;
}

// A template's truth JSON: template_to_json, with a cartilage's "bone" file name
// replaced by the inline JSON of the knee's bone (truth_templates reads it back).
nlohmann::json truth_template_json(const Template& t, const std::vector<Template>& knee) {
  nlohmann::json j = template_to_json(t);
  const Role r = role_of(t);
  if (r != Role::kFemoralCartilage && r != Role::kTibialCartilage) return j;
  const std::string stem = j.contains("bone") && j["bone"].is_string()
                               ? fs::path(j["bone"].get<std::string>()).stem().string()
                               : "";
  const Role bone_role = r == Role::kFemoralCartilage ? Role::kFemur : Role::kTibia;
  const Template* bone = nullptr;
  int count = 0;
  for (const auto& b : knee) {
    if (role_of(b) != bone_role) continue;
    ++count;
    if (b.name == stem || !bone) bone = &b;
    if (b.name == stem) break;
  }
  if (bone && (count == 1 || bone->name == stem)) j["bone"] = template_to_json(*bone);
  return j;
}

}  // namespace

Result<std::vector<Template>> truth_templates(const nlohmann::json& truth, const std::string& key) {
  auto bad = [](const std::string& m) {
    return Status::error(ErrorCode::kInvalidArgument, "knee phantom truth: " + m);
  };
  if (!truth.is_object() || !truth.contains(key) || !truth[key].is_array()) {
    return bad("expected an array \"" + key + "\"");
  }
  std::vector<Template> out;
  for (std::size_t i = 0; i < truth[key].size(); ++i) {
    nlohmann::json j = truth[key][i];
    const JsonPath at{"truth", key + "[" + std::to_string(i) + "]"};
    std::string base_dir;
    fs::path tmp;
    if (j.is_object() && j.contains("bone") && j["bone"].is_object()) {
      // The inline bone, through a temporary file next to nothing else.
      std::error_code ec;
      const fs::path dir = fs::temp_directory_path(ec);
      if (ec) return Status::error(ErrorCode::kIoError, "no temporary directory: " + ec.message());
      std::random_device rd;
      tmp =
          dir / ("voxmesh_truth_bone_" + std::to_string(rd()) + "_" + std::to_string(i) + ".json");
      {
        std::ofstream f(tmp);
        f << j["bone"].dump();
        if (!f) return Status::error(ErrorCode::kIoError, tmp.string() + ": cannot write");
      }
      j["bone"] = tmp.filename().string();
      base_dir = dir.string();
    }
    auto t = parse_template(j, at, base_dir);
    if (!tmp.empty()) {
      std::error_code ec;
      fs::remove(tmp, ec);
    }
    if (!t) return t.status();
    out.push_back(std::move(*t));
  }
  return out;
}

Status KneePhantomOptions::validate() const {
  if (templates.empty()) return bad_option("templates: no knee file or directory given");
  if (!(voxel_mm > 0) || !std::isfinite(voxel_mm))
    return bad_option("voxel must be a number > 0 mm");
  if (!(length_fraction >= 0 && length_fraction < 0.5)) {
    return bad_option("length perturbation fraction must be in [0, 0.5)");
  }
  if (!(angle_deg >= 0 && angle_deg <= 45))
    return bad_option("angle perturbation must be in [0, 45] deg");
  if (!(gap_mm > 0 && gap_mm <= 5)) return bad_option("seating gap must be in (0, 5] mm");
  if (!(seat_column_mm > 0 && seat_column_mm <= 5)) {
    return bad_option("seating column spacing must be in (0, 5] mm");
  }
  if (!(max_rotation_deg >= 0 && max_rotation_deg <= 180)) {
    return bad_option("maximum rotation must be in [0, 180] deg");
  }
  if (!(max_translation_mm >= 0) || !std::isfinite(max_translation_mm)) {
    return bad_option("maximum translation must be a finite number >= 0 mm");
  }
  if (!(margin_mm >= 0) || !std::isfinite(margin_mm)) return bad_option("margin must be >= 0 mm");
  if (max_voxels <= 0) return bad_option("maximum voxel count must be > 0");
  return deformation.validate();
}

const std::map<Label, std::string>& knee_label_layout() {
  static const std::map<Label, std::string> layout = {{1, "femoral cartilage"},
                                                      {2, "medial tibial cartilage"},
                                                      {3, "lateral tibial cartilage"},
                                                      {5, "femur"},
                                                      {6, "tibia"},
                                                      {9, "lateral meniscus"},
                                                      {10, "medial meniscus"}};
  return layout;
}

Result<KneePhantom> make_knee_phantom(const KneePhantomOptions& options,
                                      const ProgressCallback& progress) {
  VOXMESH_RETURN_IF_ERROR(options.validate());
  auto loaded = load_knee(options.templates);
  if (!loaded) return loaded.status();
  std::vector<Template> knee = std::move(*loaded);
  if (knee.empty()) return bad_option(options.templates + ": no templates");

  std::mt19937_64 rng(options.seed);
  report_progress(progress, "perturb", 0);
  nlohmann::json perturbation = nlohmann::json::array();
  for (const auto& group : perturbation_groups(knee)) {
    perturb_group(&knee, group, options, rng, &perturbation);
  }
  const std::vector<Template> perturbed = knee;
  // Pose and deformation draws come after the perturbation draws, fixed in number.
  const std::mt19937_64 rng_after_perturbation = rng;

  double gap = options.gap_mm;
  for (int attempt = 0;; ++attempt) {
    report_progress(progress, "seat", 0);
    std::vector<Template> assembled = perturbed;
    nlohmann::json seating = nlohmann::json::object();
    seat(&assembled, gap, options.seat_column_mm, &seating);

    std::mt19937_64 r = rng_after_perturbation;
    const PoseDraw pd = draw_pose(r);
    std::vector<const Template*> ptrs;
    for (const auto& t : assembled) ptrs.push_back(&t);
    const Box assembled_box = Solids(ptrs).bounds();
    const Eigen::Vector3d c = centre(assembled_box);
    const double angle = pd.angle_fraction * options.max_rotation_deg * M_PI / 180;
    const Eigen::Affine3d right_pose =
        Eigen::Translation3d(c + pd.direction * pd.length_fraction * options.max_translation_mm) *
        Eigen::AngleAxisd(angle, pd.axis) * Eigen::Translation3d(-c);
    std::vector<Template> posed_right;
    for (const auto& t : assembled) posed_right.push_back(transformed(t, right_pose));
    std::vector<const Template*> pr;
    for (const auto& t : posed_right) pr.push_back(&t);
    const Box posed_box = Solids(pr).bounds();
    auto def = make_random_deformation(options.deformation, posed_box, r);
    if (!def) return def.status();

    KneePhantom ph;
    ph.assembled = assembled;
    ph.pose = right_pose;
    ph.deformation = *def;
    // Medial-lateral axis: lateral -> medial meniscus centre, perpendicular to the
    // proximal axis (the seating axis); world x without a pair of menisci.
    Eigen::Vector3d ml = Eigen::Vector3d::UnitX();
    {
      const Template *medial = nullptr, *lateral = nullptr;
      for (const auto& t : assembled) {
        if (const auto* m = std::get_if<MeniscusParams>(&t.params)) {
          (m->side == MeniscusParams::Side::kMedial ? medial : lateral) = &t;
        }
      }
      if (medial && lateral) {
        const Eigen::Vector3d d = std::get<MeniscusParams>(medial->params).frame.origin -
                                  std::get<MeniscusParams>(lateral->params).frame.origin;
        const Eigen::Vector3d a =
            Eigen::Vector3d(seating["axis"][0].get<double>(), seating["axis"][1].get<double>(),
                            seating["axis"][2].get<double>());
        const Eigen::Vector3d p = d - d.dot(a) * a;
        if (p.norm() > 1e-6) ml = p.normalized();
      }
    }
    const bool left = options.side == KneePhantomOptions::Side::kLeft;
    if (left) {
      // Mirror through the sagittal plane (through c, normal ml) in template space; in
      // the phantom that is the mirror through the posed plane, world_mirror.
      Eigen::Affine3d mirror = Eigen::Affine3d::Identity();
      mirror.linear() = Eigen::Matrix3d::Identity() - 2 * ml * ml.transpose();
      mirror.translation() = c - mirror.linear() * c;
      const Eigen::Affine3d world_mirror = right_pose * mirror * right_pose.inverse();
      ph.pose = right_pose * mirror;
      ph.deformation = def->transformed(world_mirror.linear(), world_mirror.translation());
    }
    for (const auto& t : assembled) ph.posed.push_back(transformed(t, ph.pose));

    report_progress(progress, "voxelise", 0);
    auto vox = voxelise_deformed(ph.posed, ph.deformation, options);
    if (!vox) return vox.status();
    if (vox->overlap_voxels > 0 && attempt < 3) {
      gap *= 2;
      continue;
    }
    ph.image = std::move(vox->image);
    ph.overlaps = vox->overlaps;
    ph.overlap_voxels = vox->overlap_voxels;
    for (const auto& [label, count] : image::label_counts(ph.image)) {
      if (label != kBackground) ph.voxel_counts[label] = count;
    }

    // The truth.
    nlohmann::json& truth = ph.truth;
    const double voxel_volume = ph.image.geometry().voxel_volume();
    truth["schema"] = "voxmesh-knee-phantom/1";
    truth["seed"] = options.seed;
    truth["side"] = left ? "left" : "right";
    truth["voxel_mm"] = options.voxel_mm;
    truth["templates_source"] = options.templates;
    truth["ranges"] = {{"length_fraction", options.length_fraction},
                       {"angle_deg", options.angle_deg},
                       {"max_rotation_deg", options.max_rotation_deg},
                       {"max_translation_mm", options.max_translation_mm},
                       {"max_displacement_mm", options.deformation.max_displacement_mm},
                       {"gradient_bound", options.deformation.gradient_bound},
                       {"deformation_count", options.deformation.count},
                       {"deformation_width_mm",
                        {options.deformation.min_width_mm, options.deformation.max_width_mm}}};
    nlohmann::json labels = nlohmann::json::object();
    for (const auto& t : ph.posed) labels[std::to_string(t.label)] = t.name;
    truth["labels"] = labels;
    truth["perturbation"] = perturbation;
    truth["seating"] = seating;
    truth["seating"]["attempts"] = attempt + 1;
    truth["pose"] = {
        {"matrix", affine_json(ph.pose)},
        {"maps", "assembled_templates -> templates"},
        {"rotation_axis", vec_json(pd.axis)},
        {"rotation_deg", angle * 180 / M_PI},
        {"rotation_centre", vec_json(c)},
        {"translation", vec_json(pd.direction * pd.length_fraction * options.max_translation_mm)},
        {"mirrored", left},
        {"sagittal_normal", vec_json(ml)}};
    truth["deformation"] = ph.deformation.to_json();
    nlohmann::json assembled_json = nlohmann::json::array(), posed_json = nlohmann::json::array();
    for (const auto& t : ph.assembled)
      assembled_json.push_back(truth_template_json(t, ph.assembled));
    for (const auto& t : ph.posed) posed_json.push_back(truth_template_json(t, ph.posed));
    truth["assembled_templates"] = assembled_json;
    truth["templates"] = posed_json;
    const auto& g = ph.image.geometry();
    truth["image"] = {{"size", {g.size()[0], g.size()[1], g.size()[2]}},
                      {"spacing", vec_json(g.spacing())},
                      {"origin", vec_json(g.origin())},
                      {"direction", "identity"}};
    nlohmann::json counts = nlohmann::json::object(), volumes = nlohmann::json::object();
    for (const auto& [label, count] : ph.voxel_counts) {
      counts[std::to_string(label)] = count;
      volumes[std::to_string(label)] = static_cast<double>(count) * voxel_volume;
    }
    truth["voxel_counts"] = counts;
    truth["volumes_mm3"] = volumes;
    nlohmann::json pairs = nlohmann::json::array();
    for (const auto& o : ph.overlaps)
      pairs.push_back({{"labels", {o.first, o.second}}, {"voxels", o.voxels}});
    truth["overlap"] = {{"voxels", ph.overlap_voxels}, {"pairs", pairs}};
    truth["composition"] =
        "label(x) = label of templates[i] whose solid contains x + d(x) (deformation); "
        "templates[i] = transformed(assembled_templates[i], pose.matrix)";
    report_progress(progress, "voxelise", 1);
    return ph;
  }
}

}  // namespace voxmesh::templates
