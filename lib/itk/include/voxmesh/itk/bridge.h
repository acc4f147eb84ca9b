// voxmesh images <-> ITK images, for the modules that use ITK at the edge (io; fit for
// registration). They link voxmesh::itk PRIVATE and include this header from .cpp files
// only, never from a public header: no other target sees ITK.
//
// The geometry crosses in full. Size, spacing, origin and direction mean the same in
// ImageGeometry and itk::ImageBase<3> (p = origin + D * diag(spacing) * index, voxel
// centres at integer indices, D's columns the axis directions), so voxel (i, j, k) of a
// LabelImage or ScalarImage is pixel (i, j, k) of the ITK image and both put it at the same
// physical point, oblique and mirrored frames included. Pixels are copied, x fastest.
//
// The namespace is voxmesh::itk_bridge, not voxmesh::itk (the target's name): a namespace
// voxmesh::itk would hide ::itk from the code in voxmesh::io and voxmesh::fit that names
// ITK types as itk::.
#pragma once

// ITK 5.2 from Debian bundles Eigen 3.3 ("itkeigen") and reaches it from its headers
// (itkImageIOBase.h, itkSymmetricEigenAnalysis.h); our headers bring the system Eigen 3.4
// first, and the two cannot share one translation unit (same include guards, different
// macros). voxmesh::itk therefore compiles itself and every target that links it with
// ITK_USE_SYSTEM_EIGEN (lib/itk/CMakeLists.txt), which points ITK at the system Eigen:
// one Eigen in every translation unit that includes ITK, whatever the order of its
// includes (ITK's binaries expose no Eigen).
#ifndef ITK_USE_SYSTEM_EIGEN
#error "voxmesh/itk/bridge.h needs ITK_USE_SYSTEM_EIGEN: link the target to voxmesh::itk"
#endif

#include <itkImage.h>
#include <itkImageIOBase.h>

#include <cstdint>
#include <type_traits>

#include "voxmesh/core/status.h"
#include "voxmesh/core/types.h"
#include "voxmesh/image/geometry.h"
#include "voxmesh/image/label_image.h"
#include "voxmesh/image/scalar_image.h"

namespace voxmesh::itk_bridge {

using ItkLabelImage = itk::Image<std::uint16_t, 3>;
using ItkScalarImage = itk::Image<float, 3>;
static_assert(std::is_same_v<ItkLabelImage::PixelType, Label>, "labels cross unconverted");

// The geometry of the largest possible region of `image`. An ITK region may start at a
// non-zero index: the origin returned is then the physical point of that start index, so
// that index (i, j, k) here is ITK index start + (i, j, k). kTooLarge when a size does not
// fit std::int64_t or the voxel count overflows it; kInvalidGeometry as
// ImageGeometry::create (zero size, non-positive spacing, singular direction, ...).
Result<image::ImageGeometry> geometry_of(const itk::ImageBase<3>& image);

// Gives `image` the size (largest possible, buffered and requested region, all starting
// at index 0), spacing, origin and direction of `geometry`; allocates nothing.
// kInvalidGeometry when ITK refuses the geometry.
Status set_geometry(const image::ImageGeometry& geometry, itk::ImageBase<3>* image);

// The geometry of the first three axes of the file whose header `io` has read
// (ReadImageInformation); axes the file lacks get size 1, spacing 1, origin 0 and the
// identity direction. kCorruptFile for a size of zero or beyond std::int64_t,
// kInvalidGeometry as ImageGeometry::create. The messages do not name the file: the
// caller prefixes its path.
Result<image::ImageGeometry> geometry_of_header(const itk::ImageIOBase& io);

// A new ITK image with the geometry and a copy of the voxels of `image`.
// kInvalidArgument when the image does not hold one value per voxel of its geometry,
// kTooLarge when the copy cannot be allocated.
Result<ItkLabelImage::Pointer> to_itk(const image::LabelImage& image);
Result<ItkScalarImage::Pointer> to_itk(const image::ScalarImage& image);

// The geometry (geometry_of, with its errors) and a copy of the pixels of `image`.
// kInvalidArgument unless the whole largest possible region is buffered (not a streamed
// piece, not unallocated); kTooLarge when the copy cannot be allocated.
Result<image::LabelImage> from_itk(const ItkLabelImage& image);
Result<image::ScalarImage> from_itk(const ItkScalarImage& image);

}  // namespace voxmesh::itk_bridge
