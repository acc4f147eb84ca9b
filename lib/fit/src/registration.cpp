#include "voxmesh/fit/registration.h"

#include <itkAffineTransform.h>
#include <itkBSplineTransform.h>
#include <itkBSplineTransformParametersAdaptor.h>
#include <itkGradientDescentOptimizerv4.h>
#include <itkImageMaskSpatialObject.h>
#include <itkImageRegistrationMethodv4.h>
#include <itkMeanSquaresImageToImageMetricv4.h>
#include <itkRegistrationParameterScalesFromPhysicalShift.h>
#include <itkRegularStepGradientDescentOptimizerv4.h>
#include <itkSimilarity3DTransform.h>
#include <itkVersorRigid3DTransform.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <sstream>
#include <string>
#include <utility>

#include "voxmesh/image/trilinear.h"
#include "voxmesh/itk/bridge.h"
#include "voxmesh/itk/exception.h"

namespace voxmesh::fit {

using BSpline = itk::BSplineTransform<double, 3, 3>;

class RegistrationTransform::Impl {
 public:
  Eigen::Matrix3d matrix = Eigen::Matrix3d::Identity();
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  BSpline::ConstPointer bspline;  // null: none
};

RegistrationTransform::RegistrationTransform(std::unique_ptr<const Impl> impl)
    : impl_(std::move(impl)) {}
RegistrationTransform::~RegistrationTransform() = default;

std::shared_ptr<const RegistrationTransform> RegistrationTransform::linear(
    const Eigen::Matrix3d& matrix, const Eigen::Vector3d& offset) {
  auto impl = std::make_unique<Impl>();
  impl->matrix = matrix;
  impl->offset = offset;
  return std::make_shared<const RegistrationTransform>(std::move(impl));
}

Eigen::Vector3d RegistrationTransform::map(const Eigen::Vector3d& x) const {
  Eigen::Vector3d y = x;
  if (impl_->bspline) {
    BSpline::InputPointType p;
    for (int a = 0; a < 3; ++a) p[a] = x[a];
    const BSpline::OutputPointType q = impl_->bspline->TransformPoint(p);
    for (int a = 0; a < 3; ++a) y[a] = q[a];
  }
  return impl_->matrix * y + impl_->offset;
}
const Eigen::Matrix3d& RegistrationTransform::linear_matrix() const { return impl_->matrix; }
const Eigen::Vector3d& RegistrationTransform::linear_offset() const { return impl_->offset; }
bool RegistrationTransform::has_bspline() const { return impl_->bspline.IsNotNull(); }

PointMapFunction RegistrationResult::point_map() const {
  std::shared_ptr<const RegistrationTransform> t = transform;
  return [t](const Eigen::Vector3d& x) { return t->map(x); };
}

nlohmann::json RegistrationResult::to_json() const {
  nlohmann::json j;
  j["initial_candidate"] = initial_candidate;
  j["seconds"] = seconds;
  nlohmann::json st = nlohmann::json::array();
  for (const RegistrationStage& s : stages) {
    st.push_back({{"name", s.name},
                  {"metric_before", s.metric_before},
                  {"metric_after", s.metric_after},
                  {"dice_after", s.dice_after},
                  {"iterations", s.iterations},
                  {"seconds", s.seconds},
                  {"stop", s.stop}});
  }
  j["stages"] = st;
  if (transform) {
    nlohmann::json m = nlohmann::json::array();
    for (int r = 0; r < 3; ++r) {
      m.push_back({transform->linear_matrix()(r, 0), transform->linear_matrix()(r, 1),
                   transform->linear_matrix()(r, 2)});
    }
    j["linear_matrix"] = m;
    const Eigen::Vector3d& t = transform->linear_offset();
    j["linear_offset"] = {t[0], t[1], t[2]};
    j["bspline"] = transform->has_bspline();
  }
  j["options"] = options;
  return j;
}

namespace {

using Image = itk::Image<float, 3>;
using Metric = itk::MeanSquaresImageToImageMetricv4<Image, Image>;
using Scales = itk::RegistrationParameterScalesFromPhysicalShift<Metric>;
using Optimizer = itk::ObjectToObjectOptimizerBaseTemplate<double>;
using Mask = itk::ImageMaskSpatialObject<3>;

Status bad(const std::string& message) {
  return Status::error(ErrorCode::kInvalidArgument, "registration: " + message);
}

double since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// x -> a * x + b.
struct Linear {
  Eigen::Matrix3d a = Eigen::Matrix3d::Identity();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
};

// The rotation nearest to m (polar decomposition through the SVD).
Eigen::Matrix3d nearest_rotation(const Eigen::Matrix3d& m) {
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  d(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1 : 1;
  return svd.matrixU() * d * svd.matrixV().transpose();
}

double scale_of(const Linear& l) {
  const double det = l.a.determinant();
  return det > 0 ? std::cbrt(det) : 1.0;
}

// Centroid and covariance (mm, mm^2) of the voxel centres with a negative distance.
struct Moments {
  std::int64_t count = 0;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
};
Moments inside_moments(const image::ScalarImage& field) {
  const auto& n = field.size();
  const image::ImageGeometry& g = field.geometry();
  struct Acc {
    std::int64_t count = 0;
    Eigen::Vector3d s = Eigen::Vector3d::Zero();
    Eigen::Matrix3d ss = Eigen::Matrix3d::Zero();
  };
  // Sums relative to the grid origin, in index units, for accuracy; converted at the end.
  const Acc acc = tbb::parallel_reduce(
      tbb::blocked_range<std::int64_t>(0, n[2]), Acc{},
      [&](const auto& range, Acc a) {
        for (std::int64_t k = range.begin(); k != range.end(); ++k)
          for (std::int64_t j = 0; j < n[1]; ++j)
            for (std::int64_t i = 0; i < n[0]; ++i) {
              if (field.at(i, j, k) >= 0) continue;
              const Eigen::Vector3d p(static_cast<double>(i), static_cast<double>(j),
                                      static_cast<double>(k));
              ++a.count;
              a.s += p;
              a.ss += p * p.transpose();
            }
        return a;
      },
      [](Acc x, const Acc& y) {
        x.count += y.count;
        x.s += y.s;
        x.ss += y.ss;
        return x;
      });
  Moments m;
  m.count = acc.count;
  if (acc.count == 0) return m;
  const Eigen::Vector3d mean = acc.s / double(acc.count);
  const Eigen::Matrix3d cov = acc.ss / double(acc.count) - mean * mean.transpose();
  const Eigen::Matrix3d& l = g.index_to_physical_matrix();
  m.centroid = g.index_to_physical(mean);
  m.covariance = l * cov * l.transpose();
  return m;
}

bool ignored(const std::vector<RegistrationOptions::HalfSpace>& ignore, const Eigen::Vector3d& x) {
  for (const auto& h : ignore)
    if (h.normal.dot(x) > h.offset) return true;
  return false;
}

// Mean squares and Dice of a map, on the fixed grid subsampled with a stride so that at most
// ~1.5 M voxels are visited (stride 1 on test-sized grids).
class Evaluator {
 public:
  Evaluator(const RegistrationImages& images,
            const std::vector<RegistrationOptions::HalfSpace>& ignore)
      : images_(images), moving_(images.moving), ignore_(ignore) {
    const double n = double(images.fixed.num_voxels());
    stride_ = std::max<std::int64_t>(1, std::int64_t(std::ceil(std::cbrt(n / 1.5e6))));
  }
  struct Value {
    double metric = 0;
    double dice = 0;
  };
  // The metric divides the patient's distance by `scale` (rescale_moving).
  Value operator()(const std::function<Eigen::Vector3d(const Eigen::Vector3d&)>& map,
                   double scale = 1.0) const {
    const double inv_scale = 1.0 / scale;
    const image::ScalarImage& f = images_.fixed;
    const image::ImageGeometry& mg = images_.moving.geometry();
    const auto& n = f.size();
    struct Acc {
      double sq = 0;
      std::int64_t valid = 0, fin = 0, min = 0, both = 0;
    };
    const std::int64_t nk = (n[2] + stride_ - 1) / stride_;
    const Acc acc = tbb::parallel_reduce(
        tbb::blocked_range<std::int64_t>(0, nk), Acc{},
        [&](const auto& range, Acc a) {
          for (std::int64_t kk = range.begin(); kk != range.end(); ++kk) {
            const std::int64_t k = kk * stride_;
            for (std::int64_t j = 0; j < n[1]; j += stride_)
              for (std::int64_t i = 0; i < n[0]; i += stride_) {
                const double fv = f.at(i, j, k);
                const Eigen::Vector3d x = f.geometry().index_to_physical(Eigen::Vector3d(i, j, k));
                if (ignored(ignore_, x)) continue;
                const Eigen::Vector3d y = map(x);
                const Eigen::Vector3d c = mg.physical_to_index(y);
                bool inside_domain = true;
                for (int d = 0; d < 3; ++d) {
                  if (!(c[d] >= 0 && c[d] <= double(mg.size()[d] - 1))) inside_domain = false;
                }
                const bool fi = fv < 0;
                bool mi = false;
                if (inside_domain) {
                  const double mv = moving_.value(y) * inv_scale;
                  a.sq += (fv - mv) * (fv - mv);
                  ++a.valid;
                  mi = mv < 0;
                }
                a.fin += fi;
                a.min += mi;
                a.both += fi && mi;
              }
          }
          return a;
        },
        [](Acc x, const Acc& y) {
          x.sq += y.sq;
          x.valid += y.valid;
          x.fin += y.fin;
          x.min += y.min;
          x.both += y.both;
          return x;
        });
    Value v;
    v.metric = acc.valid > 0 ? acc.sq / double(acc.valid) : std::numeric_limits<double>::infinity();
    v.dice = acc.fin + acc.min > 0 ? 2.0 * double(acc.both) / double(acc.fin + acc.min) : 0.0;
    return v;
  }
  Value operator()(const Linear& l) const {
    return (*this)([&l](const Eigen::Vector3d& x) -> Eigen::Vector3d { return l.a * x + l.b; },
                   scale_of(l));
  }

 private:
  const RegistrationImages& images_;
  image::TrilinearField moving_;
  const std::vector<RegistrationOptions::HalfSpace>& ignore_;
  std::int64_t stride_ = 1;
};

// Everything the ITK stages share.
struct Context {
  Image::Pointer fixed, moving;
  Image::Pointer original_moving;  // unscaled
  Mask::Pointer mask;              // |fixed| <= band_mm, or null
  const RegistrationOptions* options = nullptr;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();  // fixed centroid: centre of rotation
};

template <class T>
Eigen::Vector3d to_eigen(const T& v) {
  return Eigen::Vector3d(v[0], v[1], v[2]);
}

// One ITK v4 registration (multi-resolution), the transform optimised in place.
template <class TTransform>
Status run_method(
    const Context& ctx, TTransform* transform,
    const std::function<Optimizer::Pointer(Metric*)>& make_optimizer,
    const std::vector<int>& shrink, const std::vector<double>& sigma,
    const itk::Transform<double, 3, 3>* moving_initial,
    const std::function<void(typename itk::ImageRegistrationMethodv4<Image, Image, TTransform>*)>&
        configure,
    double sampling, RegistrationStage* stage) {
  using Method = itk::ImageRegistrationMethodv4<Image, Image, TTransform>;
  try {
    auto metric = Metric::New();
    if (ctx.mask) metric->SetFixedImageMask(ctx.mask);
    Optimizer::Pointer optimizer = make_optimizer(metric);
    auto method = Method::New();
    method->SetFixedImage(ctx.fixed);
    method->SetMovingImage(ctx.moving);
    method->SetMetric(metric);
    method->SetOptimizer(optimizer);
    method->SetInitialTransform(transform);
    method->InPlaceOn();
    if (moving_initial != nullptr) method->SetMovingInitialTransform(moving_initial);
    const auto levels = static_cast<unsigned>(shrink.size());
    typename Method::ShrinkFactorsArrayType factors(levels);
    typename Method::SmoothingSigmasArrayType sigmas(levels);
    for (unsigned l = 0; l < levels; ++l) {
      factors[l] = static_cast<typename Method::ShrinkFactorsArrayType::ValueType>(shrink[l]);
      sigmas[l] = sigma[l];
    }
    method->SetNumberOfLevels(levels);
    method->SetShrinkFactorsPerLevel(factors);
    method->SetSmoothingSigmasPerLevel(sigmas);
    method->SetSmoothingSigmasAreSpecifiedInPhysicalUnits(true);
    const RegistrationOptions& o = *ctx.options;
    if (sampling < 1) {
      method->SetMetricSamplingStrategy(Method::MetricSamplingStrategyEnum::RANDOM);
      method->SetMetricSamplingPercentage(sampling);
      method->MetricSamplingReinitializeSeed(static_cast<int>(o.seed));
    }
    if (o.threads > 0) {
      method->SetNumberOfWorkUnits(static_cast<itk::ThreadIdType>(o.threads));
      optimizer->SetNumberOfWorkUnits(static_cast<itk::ThreadIdType>(o.threads));
    }
    if (configure) configure(method);
    int iterations = 0;
    optimizer->AddObserver(itk::IterationEvent(),
                           [&iterations](const itk::EventObject&) { ++iterations; });
    method->Update();
    stage->iterations = iterations;
    stage->stop = optimizer->GetStopConditionDescription();
  } catch (const itk::ExceptionObject& e) {
    return Status::error(ErrorCode::kInternal, "registration (" + stage->name +
                                                   "): ITK: " + itk_bridge::exception_reason(e));
  } catch (const std::exception& e) {
    return Status::error(ErrorCode::kInternal,
                         "registration (" + stage->name + "): " + std::string(e.what()));
  }
  return Status::ok();
}

std::function<Optimizer::Pointer(Metric*)> regular_step(const RegistrationOptions& o) {
  return [&o](Metric* metric) -> Optimizer::Pointer {
    auto scales = Scales::New();
    scales->SetMetric(metric);
    auto opt = itk::RegularStepGradientDescentOptimizerv4<double>::New();
    opt->SetScalesEstimator(scales);
    opt->SetLearningRate(o.linear_learning_rate);
    opt->SetMinimumStepLength(o.linear_min_step);
    opt->SetNumberOfIterations(static_cast<itk::SizeValueType>(o.linear_iterations));
    opt->SetRelaxationFactor(0.5);
    opt->SetGradientMagnitudeTolerance(1e-8);
    opt->SetDoEstimateLearningRateOnce(false);
    opt->SetDoEstimateLearningRateAtEachIteration(false);
    return opt.GetPointer();
  };
}

template <class TTransform>
Linear linear_of(const TTransform& t) {
  Linear l;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) l.a(r, c) = t.GetMatrix()(r, c);
  l.b = to_eigen(t.GetOffset());
  return l;
}

// The translation of a centred transform x -> m (x - c) + c + t that equals x -> m x + b.
itk::Vector<double, 3> centred_translation(const Eigen::Matrix3d& m, const Eigen::Vector3d& b,
                                           const Eigen::Vector3d& c) {
  const Eigen::Vector3d t = b - c + m * c;
  itk::Vector<double, 3> out;
  for (int a = 0; a < 3; ++a) out[a] = t[a];
  return out;
}

itk::Point<double, 3> itk_point(const Eigen::Vector3d& p) {
  itk::Point<double, 3> out;
  for (int a = 0; a < 3; ++a) out[a] = p[a];
  return out;
}

itk::Versor<double> versor_of(const Eigen::Matrix3d& r) {
  itk::Matrix<double, 3, 3> m;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) m(i, j) = r(i, j);
  itk::Versor<double> v;
  v.Set(m);
  return v;
}

Status run_rigid(const Context& ctx, Linear* current, RegistrationStage* stage) {
  using T = itk::VersorRigid3DTransform<double>;
  auto t = T::New();
  const Eigen::Matrix3d r = nearest_rotation(current->a);
  t->SetCenter(itk_point(ctx.centre));
  t->SetRotation(versor_of(r));
  t->SetTranslation(centred_translation(r, current->b, ctx.centre));
  const RegistrationOptions& o = *ctx.options;
  if (Status s = run_method<T>(ctx, t, regular_step(o), o.linear_shrink, o.linear_smoothing_mm,
                               nullptr, {}, o.sampling, stage);
      !s) {
    return s;
  }
  *current = linear_of(*t);
  return Status::ok();
}

// The moving distance map divided by the linear map's scale s = det(A)^(1/3): for a
// similarity x -> s R x + b that maps the template onto the patient, M(T x) = s F(x) (the
// distance scales with the shape), so mean squares of F - M o T is not zero at the truth and
// the far field pulls s towards 1 (measured: s = 1.07 for a true 1.15). F - (M / s) o T is
// zero there; s comes from the previous estimate (fixed-point rounds).
Status rescale_moving(Context* ctx, const Linear& current) {
  const double s = scale_of(current);
  try {
    auto scaled = Image::New();
    scaled->CopyInformation(ctx->original_moving);
    scaled->SetRegions(ctx->original_moving->GetLargestPossibleRegion());
    scaled->Allocate();
    const float* in = ctx->original_moving->GetBufferPointer();
    float* out = scaled->GetBufferPointer();
    const std::size_t n = ctx->original_moving->GetLargestPossibleRegion().GetNumberOfPixels();
    for (std::size_t i = 0; i < n; ++i) out[i] = static_cast<float>(in[i] / s);
    ctx->moving = scaled;
  } catch (const itk::ExceptionObject& e) {
    return Status::error(ErrorCode::kTooLarge,
                         "registration: ITK: " + itk_bridge::exception_reason(e));
  }
  return Status::ok();
}

Status run_similarity(const Context& ctx, Linear* current, RegistrationStage* stage) {
  using T = itk::Similarity3DTransform<double>;
  auto t = T::New();
  const double det = current->a.determinant();
  const double s = det > 0 ? std::cbrt(det) : 1.0;
  const Eigen::Matrix3d r = nearest_rotation(current->a / s);
  t->SetCenter(itk_point(ctx.centre));
  t->SetRotation(versor_of(r));
  t->SetScale(s);
  t->SetTranslation(centred_translation(s * r, current->b, ctx.centre));
  const RegistrationOptions& o = *ctx.options;
  if (Status st = run_method<T>(ctx, t, regular_step(o), o.linear_shrink, o.linear_smoothing_mm,
                                nullptr, {}, o.sampling, stage);
      !st) {
    return st;
  }
  *current = linear_of(*t);
  return Status::ok();
}

Status run_affine(const Context& ctx, Linear* current, RegistrationStage* stage) {
  using T = itk::AffineTransform<double, 3>;
  auto t = T::New();
  t->SetCenter(itk_point(ctx.centre));
  T::MatrixType m;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) m(i, j) = current->a(i, j);
  t->SetMatrix(m);
  t->SetTranslation(centred_translation(current->a, current->b, ctx.centre));
  const RegistrationOptions& o = *ctx.options;
  if (Status s = run_method<T>(ctx, t, regular_step(o), o.linear_shrink, o.linear_smoothing_mm,
                               nullptr, {}, o.sampling, stage);
      !s) {
    return s;
  }
  *current = linear_of(*t);
  return Status::ok();
}

// The B-spline on top of `linear` (moving initial transform): the map is linear(b(x)).
Status run_bspline(const Context& ctx, const Linear& linear, BSpline::Pointer* out,
                   RegistrationStage* stage) {
  const RegistrationOptions& o = *ctx.options;
  auto affine = itk::AffineTransform<double, 3>::New();
  {
    itk::AffineTransform<double, 3>::MatrixType m;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) m(i, j) = linear.a(i, j);
    affine->SetMatrix(m);
    itk::Vector<double, 3> b;
    for (int a = 0; a < 3; ++a) b[a] = linear.b[a];
    affine->SetOffset(b);
  }
  // The domain: the fixed grid's box of voxel centres (every template node is inside it,
  // registration_images.h).
  auto bspline = BSpline::New();
  BSpline::PhysicalDimensionsType dims;
  BSpline::MeshSizeType mesh;
  BSpline::OriginType origin;
  BSpline::DirectionType direction;
  direction.SetIdentity();
  const Image::SizeType size = ctx.fixed->GetLargestPossibleRegion().GetSize();
  for (unsigned a = 0; a < 3; ++a) {
    origin[a] = ctx.fixed->GetOrigin()[a];
    dims[a] = ctx.fixed->GetSpacing()[a] * double(size[a] - 1);
    mesh[a] = static_cast<unsigned>(std::max(1.0, std::round(dims[a] / o.bspline_grid_mm)));
  }
  bspline->SetTransformDomainOrigin(origin);
  bspline->SetTransformDomainPhysicalDimensions(dims);
  bspline->SetTransformDomainMeshSize(mesh);
  bspline->SetTransformDomainDirection(direction);
  bspline->SetIdentity();

  using Method = itk::ImageRegistrationMethodv4<Image, Image, BSpline>;
  typename Method::TransformParametersAdaptorsContainerType adaptors;
  for (std::size_t l = 0; l < o.bspline_shrink.size(); ++l) {
    BSpline::MeshSizeType level_mesh;
    for (unsigned a = 0; a < 3; ++a) level_mesh[a] = mesh[a] << l;
    auto adaptor = itk::BSplineTransformParametersAdaptor<BSpline>::New();
    adaptor->SetRequiredTransformDomainOrigin(origin);
    adaptor->SetRequiredTransformDomainPhysicalDimensions(dims);
    adaptor->SetRequiredTransformDomainMeshSize(level_mesh);
    adaptor->SetRequiredTransformDomainDirection(direction);
    adaptor->SetTransform(bspline);
    adaptors.push_back(adaptor.GetPointer());
  }
  const double step = ctx.fixed->GetSpacing()[0];
  const auto make_optimizer = [&o, step](Metric*) -> Optimizer::Pointer {
    // Regular-step descent: the step (the whole parameter vector's norm, mm) starts at one
    // voxel and halves whenever the gradient turns back; every B-spline parameter is a
    // displacement (mm), so unit scales, not estimated (the estimator costs one pass over
    // the samples per parameter, and estimating the learning rate at every step cost
    // 170 ms per iteration on a 60^3 grid).
    auto opt = itk::RegularStepGradientDescentOptimizerv4<double>::New();
    itk::OptimizerParameters<double> unit(3);
    unit.Fill(1.0);
    opt->SetScales(unit);
    opt->SetLearningRate(step);
    opt->SetMinimumStepLength(0.01 * step);
    opt->SetRelaxationFactor(0.5);
    opt->SetGradientMagnitudeTolerance(1e-8);
    opt->SetNumberOfIterations(static_cast<itk::SizeValueType>(o.bspline_iterations));
    return opt.GetPointer();
  };
  const auto configure = [&adaptors](Method* method) {
    method->SetTransformParametersAdaptorsPerLevel(adaptors);
  };
  if (Status s =
          run_method<BSpline>(ctx, bspline, make_optimizer, o.bspline_shrink,
                              o.bspline_smoothing_mm, affine, configure, o.bspline_sampling, stage);
      !s) {
    return s;
  }
  *out = bspline;
  return Status::ok();
}

std::string candidate_name(const Eigen::Vector3d& s) {
  std::string out = "S=diag(";
  for (int a = 0; a < 3; ++a) {
    out += s[a] > 0 ? "+1" : "-1";
    if (a < 2) out += ",";
  }
  return out + ")";
}

nlohmann::json options_json(const RegistrationOptions& o) {
  nlohmann::json extra = nlohmann::json::array();
  for (const LinearCandidate& c : o.candidates) extra.push_back(c.name);
  nlohmann::json ignore = nlohmann::json::array();
  for (const auto& h : o.ignore)
    ignore.push_back({{"normal", {h.normal[0], h.normal[1], h.normal[2]}}, {"offset", h.offset}});
  return {{"centres", o.centres},
          {"ignore", ignore},
          {"principal_axes", o.principal_axes},
          {"candidates", extra},
          {"rigid_candidates", o.rigid_candidates},
          {"rigid", o.rigid},
          {"similarity", o.similarity},
          {"affine", o.affine},
          {"bspline", o.bspline},
          {"linear_shrink", o.linear_shrink},
          {"linear_smoothing_mm", o.linear_smoothing_mm},
          {"linear_iterations", o.linear_iterations},
          {"linear_learning_rate", o.linear_learning_rate},
          {"linear_min_step", o.linear_min_step},
          {"bspline_grid_mm", o.bspline_grid_mm},
          {"bspline_shrink", o.bspline_shrink},
          {"bspline_smoothing_mm", o.bspline_smoothing_mm},
          {"bspline_iterations", o.bspline_iterations},
          {"sampling", o.sampling},
          {"bspline_sampling", o.bspline_sampling},
          {"band_mm", o.band_mm},
          {"scale_rounds", o.scale_rounds},
          {"seed", o.seed},
          {"threads", o.threads},
          {"max_volume_ratio", o.max_volume_ratio},
          {"min_initial_dice", o.min_initial_dice}};
}

Status check_schedule(const std::vector<int>& shrink, const std::vector<double>& sigma,
                      const std::string& name) {
  if (shrink.empty() || shrink.size() > 8) {
    return bad(name + "_shrink must hold 1 to 8 levels");
  }
  if (sigma.size() != shrink.size()) {
    return bad(name + "_smoothing_mm must hold one sigma per level of " + name + "_shrink");
  }
  for (std::size_t l = 0; l < shrink.size(); ++l) {
    if (shrink[l] < 1 || shrink[l] > 64) return bad(name + "_shrink factors must be in [1, 64]");
    if (!std::isfinite(sigma[l]) || sigma[l] < 0 || sigma[l] > 50) {
      return bad(name + "_smoothing_mm must be in [0, 50] mm");
    }
  }
  return Status::ok();
}

}  // namespace

Status RegistrationOptions::validate() const {
  if (Status s = check_schedule(linear_shrink, linear_smoothing_mm, "linear"); !s) return s;
  if (Status s = check_schedule(bspline_shrink, bspline_smoothing_mm, "bspline"); !s) return s;
  if (linear_iterations < 1 || linear_iterations > 100000) {
    return bad("linear_iterations must be in [1, 100000]");
  }
  if (bspline_iterations < 1 || bspline_iterations > 100000) {
    return bad("bspline_iterations must be in [1, 100000]");
  }
  if (!std::isfinite(linear_learning_rate) || linear_learning_rate <= 0) {
    return bad("linear_learning_rate must be > 0");
  }
  if (!std::isfinite(linear_min_step) || linear_min_step <= 0) {
    return bad("linear_min_step must be > 0");
  }
  if (!std::isfinite(bspline_grid_mm) || bspline_grid_mm < 1 || bspline_grid_mm > 1000) {
    return bad("bspline_grid_mm must be in [1, 1000] mm");
  }
  if (!std::isfinite(sampling) || sampling <= 0 || sampling > 1) {
    return bad("sampling must be in (0, 1]");
  }
  if (!std::isfinite(bspline_sampling) || bspline_sampling <= 0 || bspline_sampling > 1) {
    return bad("bspline_sampling must be in (0, 1]");
  }
  if (scale_rounds < 1 || scale_rounds > 10) return bad("scale_rounds must be in [1, 10]");
  for (const auto& h : ignore) {
    if (!h.normal.allFinite() || !std::isfinite(h.offset) || !(h.normal.norm() > 0)) {
      return bad("ignore: half-spaces need a finite, non-zero normal and a finite offset");
    }
  }
  if (rigid_candidates < 1 || rigid_candidates > 16)
    return bad("rigid_candidates must be in [1, 16]");
  if (!centres && !principal_axes && candidates.empty()) {
    return bad("no start: centres, principal_axes and candidates are all off");
  }
  for (const LinearCandidate& c : candidates) {
    if (!c.matrix.allFinite() || !c.offset.allFinite() || !(c.matrix.determinant() > 0)) {
      return bad("candidate '" + c.name + "' must be finite with a positive determinant");
    }
  }
  if (!std::isfinite(band_mm) || band_mm < 0) return bad("band_mm must be >= 0 (0: no band)");
  if (threads < 0) return bad("threads must be >= 0 (0: all cores)");
  if (!std::isfinite(max_volume_ratio) || !(max_volume_ratio > 1)) {
    return bad("max_volume_ratio must be > 1");
  }
  if (!std::isfinite(min_initial_dice) || min_initial_dice < 0 || min_initial_dice > 1) {
    return bad("min_initial_dice must be in [0, 1]");
  }
  return Status::ok();
}

namespace {

// Never worse: a stage that lowers the masks' Dice (a thin structure the optimiser slid off,
// a scale collapsing) is undone by the caller when this returns false; `stage` records the
// value kept and why.
bool keep_if_not_worse(const Evaluator::Value& after, Evaluator::Value* value,
                       RegistrationStage* stage) {
  const bool keep = !(after.dice < value->dice);
  if (keep) {
    *value = after;
  } else {
    stage->stop += "; undone: Dice fell from " + std::to_string(value->dice) + " to " +
                   std::to_string(after.dice);
  }
  stage->metric_after = value->metric;
  stage->dice_after = value->dice;
  return keep;
}

}  // namespace

Result<RegistrationResult> register_template(const RegistrationImages& images,
                                             const RegistrationOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  if (Status s = options.validate(); !s) return s;
  if (images.fixed.num_voxels() == 0 || images.moving.num_voxels() == 0) {
    return bad("empty registration images");
  }
  RegistrationResult result;
  result.options = options_json(options);

  // Initialisation.
  auto t0 = std::chrono::steady_clock::now();
  const Moments mf = inside_moments(images.fixed);
  const Moments mm = inside_moments(images.moving);
  if (mf.count == 0) return bad("the template's distance map has no inside voxel");
  if (mm.count == 0) return bad("the patient's distance map has no inside voxel");
  {
    // Both grids have the same spacing: counts compare as volumes.
    const double ratio =
        std::max(double(mf.count) / double(mm.count), double(mm.count) / double(mf.count));
    if (ratio > options.max_volume_ratio) {
      std::ostringstream msg;
      msg << "template and segmentation differ too much in size (volume ratio " << ratio
          << " > max_volume_ratio " << options.max_volume_ratio << "): is it the right label?";
      return bad(msg.str());
    }
  }
  const Evaluator evaluate(images, options.ignore);
  const double identity_metric = evaluate(Linear{}).metric;

  // The candidate starts, best mean squares first.
  struct Candidate {
    std::string name;
    Linear map;
    Evaluator::Value value;
  };
  std::vector<Candidate> candidates;
  if (options.centres) {
    Linear l;
    l.b = mm.centroid - mf.centroid;
    candidates.push_back({"centres", l, {}});
  }
  if (options.principal_axes) {
    // Eigenvectors in ascending order of eigenvalue, made proper rotations.
    const auto proper = [](const Eigen::Matrix3d& cov) {
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
      Eigen::Matrix3d v = es.eigenvectors();
      if (v.determinant() < 0) v.col(2) *= -1;
      return v;
    };
    const Eigen::Matrix3d vf = proper(mf.covariance);
    const Eigen::Matrix3d vm = proper(mm.covariance);
    const std::array<Eigen::Vector3d, 4> signs = {
        Eigen::Vector3d(1, 1, 1), Eigen::Vector3d(1, -1, -1), Eigen::Vector3d(-1, 1, -1),
        Eigen::Vector3d(-1, -1, 1)};
    for (const Eigen::Vector3d& s : signs) {
      Linear l;
      l.a = vm * s.asDiagonal() * vf.transpose();
      l.b = mm.centroid - l.a * mf.centroid;
      candidates.push_back({candidate_name(s), l, {}});
    }
  }
  for (const LinearCandidate& c : options.candidates) {
    Linear l;
    l.a = c.matrix;
    l.b = c.offset;
    candidates.push_back({c.name, l, {}});
  }
  for (Candidate& c : candidates) c.value = evaluate(c.map);
  // Best mean squares first, among the starts that overlap the patient at all (a far-off
  // start can score a lower mean squares on a thin shell's grid, where the far field
  // dominates).
  std::stable_sort(
      candidates.begin(), candidates.end(),
      [](const Candidate& a, const Candidate& b) { return a.value.metric < b.value.metric; });
  std::stable_partition(candidates.begin(), candidates.end(), [&](const Candidate& c) {
    return c.value.dice >= options.min_initial_dice;
  });
  Linear current = candidates.front().map;
  Evaluator::Value value = candidates.front().value;
  result.initial_candidate = candidates.front().name;
  {
    RegistrationStage init;
    init.name = "init";
    init.metric_before = identity_metric;
    init.metric_after = value.metric;
    init.dice_after = value.dice;
    init.seconds = since(t0);
    std::ostringstream tried;
    for (const Candidate& c : candidates)
      tried << (&c == &candidates.front() ? "" : ", ") << c.name << " " << c.value.metric;
    init.stop = result.initial_candidate + " (mean squares: " + tried.str() + ")";
    result.stages.push_back(init);
  }
  if (!(value.dice >= options.min_initial_dice)) {
    std::ostringstream msg;
    msg << "template and segmentation do not overlap after initialisation (Dice " << value.dice
        << " < min_initial_dice " << options.min_initial_dice << ")";
    return bad(msg.str());
  }

  Context ctx;
  ctx.options = &options;
  ctx.centre = mf.centroid;
  {
    auto f = itk_bridge::to_itk(images.fixed);
    if (!f) return f.status();
    auto m = itk_bridge::to_itk(images.moving);
    if (!m) return m.status();
    ctx.fixed = *f;
    ctx.moving = *m;
    ctx.original_moving = *m;
  }
  if (options.band_mm > 0 || !options.ignore.empty()) {
    auto band = itk::Image<unsigned char, 3>::New();
    band->CopyInformation(ctx.fixed);
    band->SetRegions(ctx.fixed->GetLargestPossibleRegion());
    band->Allocate();
    const std::vector<float>& fv = images.fixed.values();
    const auto& n = images.fixed.size();
    unsigned char* out = band->GetBufferPointer();
    for (std::size_t i = 0; i < fv.size(); ++i) {
      const auto ii = static_cast<std::int64_t>(i);
      const Eigen::Vector3d x = images.fixed.geometry().index_to_physical(Eigen::Vector3d(
          double(ii % n[0]), double((ii / n[0]) % n[1]), double(ii / (n[0] * n[1]))));
      out[i] = (options.band_mm <= 0 || std::abs(fv[i]) <= options.band_mm) &&
               !ignored(options.ignore, x);
    }
    ctx.mask = Mask::New();
    ctx.mask->SetImage(band);
    ctx.mask->Update();
  }

  // Rigid: from each of the best rigid_candidates starts, the lowest mean squares kept.
  if (options.rigid) {
    t0 = std::chrono::steady_clock::now();
    RegistrationStage stage;
    stage.name = "rigid";
    stage.metric_before = value.metric;
    const std::size_t runs =
        std::min(candidates.size(), static_cast<std::size_t>(options.rigid_candidates));
    Linear best;
    Evaluator::Value best_value;
    best_value.metric = std::numeric_limits<double>::infinity();
    std::string best_name, stop;
    int iterations = 0;
    for (std::size_t c = 0; c < runs; ++c) {
      Linear l = candidates[c].map;
      if (Status s = rescale_moving(&ctx, l); !s) return s;
      if (Status s = run_rigid(ctx, &l, &stage); !s) return s;
      iterations += stage.iterations;
      const Evaluator::Value v = evaluate(l);
      if (v.metric < best_value.metric) {
        best = l, best_value = v, best_name = candidates[c].name, stop = stage.stop;
      }
    }
    stage.iterations = iterations;
    stage.stop = stop + " (from " + best_name + ", best of " + std::to_string(runs) + ")";
    if (keep_if_not_worse(best_value, &value, &stage)) {
      current = best;
      result.initial_candidate = best_name;
    }
    stage.seconds = since(t0);
    result.stages.push_back(stage);
  }

  using LinearRun = Status (*)(const Context&, Linear*, RegistrationStage*);
  const std::array<std::tuple<bool, const char*, LinearRun>, 2> linear_stages = {
      std::make_tuple(options.similarity, "similarity", &run_similarity),
      std::make_tuple(options.affine, "affine", &run_affine)};
  for (const auto& [enabled, name, run] : linear_stages) {
    if (!enabled) continue;
    t0 = std::chrono::steady_clock::now();
    RegistrationStage stage;
    stage.name = name;
    stage.metric_before = value.metric;
    // scale_rounds rounds, the moving map divided by the previous round's scale
    // (rescale_moving).
    const Linear before = current;
    int iterations = 0;
    for (int round = 0; round < options.scale_rounds; ++round) {
      if (Status s = rescale_moving(&ctx, current); !s) return s;
      if (Status s = run(ctx, &current, &stage); !s) return s;
      iterations += stage.iterations;
    }
    stage.iterations = iterations;
    if (!keep_if_not_worse(evaluate(current), &value, &stage)) current = before;
    stage.seconds = since(t0);
    result.stages.push_back(stage);
  }

  auto impl = std::make_unique<RegistrationTransform::Impl>();
  impl->matrix = current.a;
  impl->offset = current.b;
  if (options.bspline) {
    t0 = std::chrono::steady_clock::now();
    RegistrationStage stage;
    stage.name = "bspline";
    stage.metric_before = value.metric;
    BSpline::Pointer bspline;
    if (Status s = rescale_moving(&ctx, current); !s) return s;
    if (Status s = run_bspline(ctx, current, &bspline, &stage); !s) return s;
    impl->bspline = bspline.GetPointer();
    const RegistrationTransform probe(std::make_unique<RegistrationTransform::Impl>(*impl));
    const Evaluator::Value after =
        evaluate([&probe](const Eigen::Vector3d& x) { return probe.map(x); }, scale_of(current));
    if (!keep_if_not_worse(after, &value, &stage)) impl->bspline = nullptr;
    stage.seconds = since(t0);
    result.stages.push_back(stage);
  }
  result.transform = std::make_shared<const RegistrationTransform>(std::move(impl));
  result.seconds = since(start);
  return result;
}

}  // namespace voxmesh::fit
