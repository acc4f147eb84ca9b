// Vista (.v) label images, read and written through libvistaio (vista_session.h).
// Private to the io module.
//
// Vista image layout: nbands x nrows x ncolumns, column fastest, so x = column, y = row,
// z = band and the flat index is that of LabelImage (x fastest). Spacing is the "voxel"
// attribute "sx sy sz". Vista has no standard origin or orientation: we read origin 0
// and identity direction unless the file carries our own attributes
//   voxmesh_origin:    "ox oy oz"                 (mm, ITK LPS)
//   voxmesh_direction: "d00 d01 d02 d10 ... d22"  (row-major; column j = axis j)
// which write_vista_image always writes, so our own files round-trip their geometry.
// Other attributes (MIA's origin3d/rotation3d, vgrid's position) are not interpreted:
// their conventions are not documented well enough to trust.
#pragma once

#include <string>

#include "voxmesh/core/status.h"
#include "voxmesh/image/label_image.h"

namespace voxmesh::io {

// Repn ubyte, short (signed, or unsigned when MIA's "repn-unsigned: 1" is present), also
// bit, sbyte, long; float/double only when every value is integral. Errors as
// read_label_image.
Result<image::LabelImage> read_vista_image(const std::string& path);

// ubyte when every label <= 255, short when <= 32767, else long (Vista's short is signed
// 16-bit, so labels above 32767 need the 32-bit repn). Atomic.
Status write_vista_image(const image::LabelImage& image, const std::string& path);

}  // namespace voxmesh::io
