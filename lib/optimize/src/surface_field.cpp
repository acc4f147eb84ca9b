#include "voxmesh/optimize/surface_field.h"

#include <cmath>
#include <sstream>
#include <utility>

#include "voxmesh/image/trilinear.h"

namespace voxmesh::optimize {

namespace {

std::string format_mm(double v) {
  std::ostringstream out;
  out << v;
  return out.str();
}

class SphereField final : public SurfaceField {
 public:
  SphereField(const Eigen::Vector3d& centre, double radius) : centre_(centre), radius_(radius) {}
  double value(const double* x, double* gradient) const override {
    const Eigen::Vector3d d = Eigen::Vector3d(x[0], x[1], x[2]) - centre_;
    const double r = d.norm();
    if (gradient != nullptr) {
      // The centre has no direction: +x there, as documented.
      const Eigen::Vector3d n = r > 0 ? Eigen::Vector3d(d / r) : Eigen::Vector3d::UnitX();
      for (int a = 0; a < 3; ++a) gradient[a] = n[a];
    }
    return r - radius_;
  }
  std::string description() const override {
    return "sphere r=" + format_mm(radius_) + " mm at (" + format_mm(centre_[0]) + ", " +
           format_mm(centre_[1]) + ", " + format_mm(centre_[2]) + ")";
  }

 private:
  Eigen::Vector3d centre_;
  double radius_;
};

class PlaneField final : public SurfaceField {
 public:
  PlaneField(const Eigen::Vector3d& point, const Eigen::Vector3d& normal)
      : point_(point), normal_(normal) {}
  double value(const double* x, double* gradient) const override {
    if (gradient != nullptr) {
      for (int a = 0; a < 3; ++a) gradient[a] = normal_[a];
    }
    return normal_.dot(Eigen::Vector3d(x[0], x[1], x[2]) - point_);
  }
  std::string description() const override {
    return "plane through (" + format_mm(point_[0]) + ", " + format_mm(point_[1]) + ", " +
           format_mm(point_[2]) + ") normal (" + format_mm(normal_[0]) + ", " +
           format_mm(normal_[1]) + ", " + format_mm(normal_[2]) + ")";
  }

 private:
  Eigen::Vector3d point_, normal_;
};

class ImageField final : public SurfaceField {
 public:
  ImageField(std::shared_ptr<const image::ScalarImage> image, std::string description)
      : image_(std::move(image)), field_(*image_), description_(std::move(description)) {}
  double value(const double* x, double* gradient) const override {
    return field_.value_and_gradient(x, gradient);
  }
  std::string description() const override { return description_; }

 private:
  std::shared_ptr<const image::ScalarImage> image_;  // owned here, referenced by field_
  image::TrilinearField field_;
  std::string description_;
};

}  // namespace

std::shared_ptr<const SurfaceField> sphere_field(const Eigen::Vector3d& centre, double radius) {
  return std::make_shared<SphereField>(centre, radius);
}

std::shared_ptr<const SurfaceField> plane_field(const Eigen::Vector3d& point,
                                                const Eigen::Vector3d& normal) {
  const double length = normal.norm();
  // A zero normal has no plane: keep it as given (phi = 0 everywhere) rather than NaN.
  return std::make_shared<PlaneField>(
      point, length > 0 ? Eigen::Vector3d(normal / length) : Eigen::Vector3d(normal));
}

std::shared_ptr<const SurfaceField> image_field(std::shared_ptr<const image::ScalarImage> image,
                                                std::string description) {
  if (!image) return nullptr;
  return std::make_shared<ImageField>(std::move(image), std::move(description));
}

}  // namespace voxmesh::optimize
