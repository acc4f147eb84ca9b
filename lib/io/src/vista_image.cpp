#include "vista_image.h"

#include <vistaio.h>

#include <algorithm>
#include <array>
#include <climits>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "image_format.h"
#include "label_conversion.h"
#include "vista_attributes.h"
#include "vista_session.h"

namespace voxmesh::io {

namespace {

// Parses exactly `n` whitespace-separated doubles.
bool parse_doubles(const char* text, int n, double* out) {
  if (text == nullptr) return false;
  const char* p = text;
  for (int i = 0; i < n; ++i) {
    char* end = nullptr;
    out[i] = std::strtod(p, &end);
    if (end == p) return false;
    p = end;
  }
  while (*p == ' ' || *p == '\t' || *p == '\n') ++p;
  return *p == '\0';
}

}  // namespace

Result<image::LabelImage> read_vista_image(const std::string& path) {
  vista::Session session;
  auto list = session.read_file(path);
  if (!list) return list.status();

  VistaIOImage found = nullptr;
  int images = 0;
  bool graphs = false;
  VistaIOAttrListPosn posn;
  for (VistaIOFirstAttr(list->get(), &posn); VistaIOAttrExists(&posn); VistaIONextAttr(&posn)) {
    if (VistaIOGetAttrRepn(&posn) == VistaIOImageRepn) {
      if (images++ == 0) found = static_cast<VistaIOImage>(posn.ptr->value);
    } else if (VistaIOGetAttrRepn(&posn) == VistaIOGraphRepn) {
      graphs = true;
    }
  }
  if (images == 0) {
    return Status::error(ErrorCode::kUnsupportedFormat,
                         path + " holds no Vista image" +
                             (graphs ? std::string(" (it holds graphs: a Vista mesh?)") : ""));
  }
  if (images > 1) {
    return Status::error(ErrorCode::kUnsupportedFormat,
                         path + " holds " + std::to_string(images) +
                             " images; a label image file must hold exactly one (3-D) image");
  }

  const std::array<std::int64_t, 3> size{VistaIOImageNColumns(found), VistaIOImageNRows(found),
                                         VistaIOImageNBands(found)};
  VistaIOAttrList attrs = VistaIOImageAttrList(found);
  Eigen::Vector3d spacing = Eigen::Vector3d::Ones();
  if (const char* voxel = vista::get_string_attr(attrs, "voxel")) {
    double v[3];
    if (!parse_doubles(voxel, 3, v)) {
      return Status::error(
          ErrorCode::kCorruptFile,
          path + ": voxel attribute \"" + printable(voxel) + "\" is not three numbers");
    }
    spacing = Eigen::Vector3d(v[0], v[1], v[2]);
  }
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  if (const char* text = vista::get_string_attr(attrs, "voxmesh_origin")) {
    double v[3];
    if (!parse_doubles(text, 3, v)) {
      return Status::error(ErrorCode::kCorruptFile,
                           path + ": voxmesh_origin attribute is not three numbers");
    }
    origin = Eigen::Vector3d(v[0], v[1], v[2]);
  }
  Eigen::Matrix3d direction = Eigen::Matrix3d::Identity();
  if (const char* text = vista::get_string_attr(attrs, "voxmesh_direction")) {
    double v[9];
    if (!parse_doubles(text, 9, v)) {
      return Status::error(ErrorCode::kCorruptFile,
                           path + ": voxmesh_direction attribute is not nine numbers");
    }
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) direction(r, c) = v[3 * r + c];
  }
  auto geometry = image::ImageGeometry::create(size, spacing, origin, direction);
  if (!geometry) {
    return Status::error(ErrorCode::kInvalidGeometry, path + ": " + geometry.status().message());
  }

  // MIA marks unsigned data stored in Vista's signed repns with "repn-unsigned: 1".
  bool is_unsigned = false;
  if (const char* u = vista::get_string_attr(attrs, "repn-unsigned")) {
    is_unsigned = std::strcmp(u, "1") == 0 || std::strcmp(u, "true") == 0;
  }
  const std::int64_t n = geometry->num_voxels();
  const void* data = VistaIOImageData(found);
  std::vector<Label> labels;
  Status converted;
  switch (VistaIOPixelRepn(found)) {
    case VistaIOBitRepn:
      converted = convert_to_labels<VistaIOBit>(data, n, path, &labels);
      break;
    case VistaIOUByteRepn:
      converted = convert_to_labels<std::uint8_t>(data, n, path, &labels);
      break;
    case VistaIOSByteRepn:
      converted = is_unsigned ? convert_to_labels<std::uint8_t>(data, n, path, &labels)
                              : convert_to_labels<std::int8_t>(data, n, path, &labels);
      break;
    case VistaIOShortRepn:
      converted = is_unsigned ? convert_to_labels<std::uint16_t>(data, n, path, &labels)
                              : convert_to_labels<std::int16_t>(data, n, path, &labels);
      break;
    case VistaIOLongRepn:
      converted = is_unsigned ? convert_to_labels<std::uint32_t>(data, n, path, &labels)
                              : convert_to_labels<std::int32_t>(data, n, path, &labels);
      break;
    case VistaIOFloatRepn:
      converted = convert_to_labels<float>(data, n, path, &labels);
      break;
    case VistaIODoubleRepn:
      converted = convert_to_labels<double>(data, n, path, &labels);
      break;
    default:
      converted = Status::error(ErrorCode::kUnsupportedFormat,
                                path + ": Vista pixel repn " +
                                    std::to_string(static_cast<int>(VistaIOPixelRepn(found))) +
                                    " is not supported");
  }
  VOXMESH_RETURN_IF_ERROR(converted);
  return image::LabelImage(std::move(geometry).value(), std::move(labels));
}

Status write_vista_image(const image::LabelImage& image, const std::string& path) {
  const auto& g = image.geometry();
  for (std::int64_t s : g.size()) {
    if (s > INT_MAX) {
      return Status::error(ErrorCode::kTooLarge, "cannot write " + path +
                                                     ": Vista image dimensions are limited to " +
                                                     std::to_string(INT_MAX));
    }
  }
  const Label max_label = *std::max_element(image.labels().begin(), image.labels().end());
  const VistaIORepnKind repn = max_label <= 255     ? VistaIOUByteRepn
                               : max_label <= 32767 ? VistaIOShortRepn
                                                    : VistaIOLongRepn;
  const std::int64_t bytes = image.num_voxels() * (repn == VistaIOUByteRepn   ? 1
                                                   : repn == VistaIOShortRepn ? 2
                                                                              : 4);
  if (bytes > INT_MAX) {
    return Status::error(ErrorCode::kTooLarge,
                         "cannot write " + path + ": Vista images are limited to 2 GiB of data");
  }
  const double spacing[3] = {g.spacing()[0], g.spacing()[1], g.spacing()[2]};
  const double origin[3] = {g.origin()[0], g.origin()[1], g.origin()[2]};
  const std::string voxel = vista::format_exact3(spacing);
  const std::string origin_text = vista::format_exact3(origin);
  std::string direction_text;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c)
      direction_text += (r + c ? " " : "") + vista::format_exact(g.direction()(r, c));

  struct Ctx {
    const Label* labels;
    int nx, ny, nz;
    VistaIORepnKind repn;
    const char* voxel;
    const char* origin;
    const char* direction;
    VistaIOAttrList list;
  } ctx{image.labels().data(),
        static_cast<int>(g.size()[0]),
        static_cast<int>(g.size()[1]),
        static_cast<int>(g.size()[2]),
        repn,
        voxel.c_str(),
        origin_text.c_str(),
        direction_text.c_str(),
        nullptr};

  vista::Session session;
  // Plain C-style body: see Session::call.
  const bool built = session.call(
      [](void* p) {
        auto* x = static_cast<Ctx*>(p);
        VistaIOImage im = VistaIOCreateImage(x->nz, x->ny, x->nx, x->repn);
        if (im == nullptr) return;
        const std::size_t n = static_cast<std::size_t>(x->nx) * x->ny * x->nz;
        void* data = VistaIOImageData(im);
        for (std::size_t i = 0; i < n; ++i) {
          if (x->repn == VistaIOUByteRepn) {
            static_cast<VistaIOUByte*>(data)[i] = static_cast<VistaIOUByte>(x->labels[i]);
          } else if (x->repn == VistaIOShortRepn) {
            static_cast<VistaIOShort*>(data)[i] = static_cast<VistaIOShort>(x->labels[i]);
          } else {
            static_cast<VistaIOLong*>(data)[i] = static_cast<VistaIOLong>(x->labels[i]);
          }
        }
        VistaIOAttrList attrs = VistaIOImageAttrList(im);
        VistaIOSetAttr(attrs, "voxel", nullptr, VistaIOStringRepn, x->voxel);
        VistaIOSetAttr(attrs, "voxmesh_origin", nullptr, VistaIOStringRepn, x->origin);
        VistaIOSetAttr(attrs, "voxmesh_direction", nullptr, VistaIOStringRepn, x->direction);
        x->list = VistaIOCreateAttrList();
        VistaIOAppendAttr(x->list, "image", nullptr, VistaIOImageRepn, im);
      },
      &ctx);
  vista::AttrListPtr list(ctx.list);
  if (!built || !list) {
    return Status::error(ErrorCode::kTooLarge, "cannot build the Vista image for " + path + ": " +
                                                   session.take_messages());
  }
  return session.write_file(list.get(), path);
}

}  // namespace voxmesh::io
