// VTK unstructured grids out (.vtu XML appended raw, .vtk legacy) and back in.
//
// What a file holds: points (in the output frame), cells of any table type (volume and
// surface), the cell array "label" (uint16, active scalars), one point or cell data array
// per attribute (Float64 as Float64, Int32 as Int32, any component count), and the field
// data array "voxmesh_frame": 3 chars spelling LPS or RAS. A char array rather than a
// string array because meshio (and so the referee) reads char arrays in both VTK formats
// but fails on string arrays. Tissue names (Mesh::label_names), when there are any, go to
// the field data char array "voxmesh_label_names": one "<label>=<name>" line per label,
// lines joined by '\n' (ParaView shows field data in its Information panel; the reader
// takes them back).
//
// Speed: the grid is built around the Mesh's own arrays (SetArray with save = 1, so VTK
// never frees them) and one vtkCellArray::SetData call; inserting 16 M cells one by one
// costs more than writing the file. Only the offsets (#cells + 1) and the cell types are
// new memory (and the points, for RAS). VTK only reads these arrays while writing, so the
// const_casts are safe.
#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkCharArray.h>
#include <vtkCommand.h>
#include <vtkDataArray.h>
#include <vtkDoubleArray.h>
#include <vtkErrorCode.h>
#include <vtkExecutive.h>
#include <vtkFieldData.h>
#include <vtkIdList.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkSmartPointer.h>
#include <vtkStringArray.h>
#include <vtkTypeInt32Array.h>
#include <vtkTypeInt64Array.h>
#include <vtkUnsignedCharArray.h>
#include <vtkUnsignedShortArray.h>
#include <vtkUnstructuredGrid.h>
#include <vtkUnstructuredGridReader.h>
#include <vtkUnstructuredGridWriter.h>
#include <vtkXMLUnstructuredGridReader.h>
#include <vtkXMLUnstructuredGridWriter.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <optional>
#include <string>
#include <utility>

#include "mesh_writers.h"

namespace voxmesh::io {
namespace {

// Collects VTK's error and warning messages instead of letting vtkOutputWindow print
// them, so a failure comes back as one Status a user can act on.
class MessageCapture : public vtkCommand {
 public:
  static MessageCapture* New() { return new MessageCapture; }
  void Execute(vtkObject* /*caller*/, unsigned long event, void* call_data) override {
    if (event == vtkCommand::ErrorEvent && error_.empty() && call_data != nullptr) {
      error_ = static_cast<const char*>(call_data);
      // VTK messages read "ERROR: In <source>, line <n>\n<Class> (0x...): <text>\n": keep
      // only <text>, the part a user can act on.
      while (!error_.empty() && (error_.back() == '\n' || error_.back() == ' ')) error_.pop_back();
      const std::size_t nl = error_.find_last_of('\n');
      if (nl != std::string::npos) error_ = error_.substr(nl + 1);
      const std::size_t object = error_.find("): ");
      if (object != std::string::npos && error_.find(" (0x") < object) {
        error_ = error_.substr(object + 3);
      }
    }
  }
  const std::string& error() const { return error_; }

 private:
  std::string error_;
};

void watch(vtkObject* object, MessageCapture* capture) {
  object->AddObserver(vtkCommand::ErrorEvent, capture);
  object->AddObserver(vtkCommand::WarningEvent, capture);
}

constexpr const char* kFrameArray = "voxmesh_frame";
constexpr const char* kLabelNamesArray = "voxmesh_label_names";
constexpr const char* kLabelArray = "label";

// A VTK array around an attribute's values (no copy).
vtkSmartPointer<vtkDataArray> wrap_attribute(const mesh::Attribute& a) {
  vtkSmartPointer<vtkDataArray> array;
  if (a.type == mesh::AttributeType::kFloat64) {
    auto d = vtkSmartPointer<vtkDoubleArray>::New();
    d->SetNumberOfComponents(a.components);
    d->SetArray(const_cast<double*>(a.real.data()), static_cast<vtkIdType>(a.real.size()),
                /*save=*/1);
    array = d;
  } else {
    auto i = vtkSmartPointer<vtkTypeInt32Array>::New();
    i->SetNumberOfComponents(a.components);
    i->SetArray(const_cast<std::int32_t*>(a.integer.data()),
                static_cast<vtkIdType>(a.integer.size()), /*save=*/1);
    array = i;
  }
  array->SetName(a.name.c_str());
  return array;
}

vtkSmartPointer<vtkUnstructuredGrid> wrap_mesh(const mesh::Mesh& m, const FramePoints& framed) {
  const vtkIdType num_cells = m.num_cells();
  auto grid = vtkSmartPointer<vtkUnstructuredGrid>::New();

  const std::vector<double>& pts = framed.values();
  vtkNew<vtkDoubleArray> coords;
  coords->SetNumberOfComponents(3);
  coords->SetArray(const_cast<double*>(pts.data()), static_cast<vtkIdType>(pts.size()),
                   /*save=*/1);
  vtkNew<vtkPoints> points;
  points->SetData(coords);
  grid->SetPoints(points);

  // vtkCellArray wants offsets and connectivity of one type. 32-bit offsets hold every
  // mesh whose connectivity has at most INT32_MAX entries (537 M tets); beyond that both
  // arrays are copied to 64 bits.
  vtkNew<vtkCellArray> cells;
  const std::int64_t conn_size = static_cast<std::int64_t>(m.connectivity.size());
  if (conn_size <= std::numeric_limits<std::int32_t>::max()) {
    vtkNew<vtkTypeInt32Array> conn;
    conn->SetArray(const_cast<std::int32_t*>(m.connectivity.data()), conn_size, /*save=*/1);
    vtkNew<vtkTypeInt32Array> offsets;
    offsets->SetNumberOfValues(num_cells + 1);
    std::int32_t* off = offsets->GetPointer(0);
    if (m.uniform_type) {
      const std::int32_t k = mesh::num_cell_nodes(*m.uniform_type);
      for (vtkIdType c = 0; c <= num_cells; ++c) off[c] = static_cast<std::int32_t>(c) * k;
    } else {
      for (vtkIdType c = 0; c <= num_cells; ++c) off[c] = static_cast<std::int32_t>(m.offsets[c]);
    }
    cells->SetData(offsets, conn);
  } else {
    vtkNew<vtkTypeInt64Array> conn;
    conn->SetNumberOfValues(conn_size);
    vtkTypeInt64* dst = conn->GetPointer(0);
    for (std::int64_t i = 0; i < conn_size; ++i) dst[i] = m.connectivity[i];
    vtkNew<vtkTypeInt64Array> offsets;
    offsets->SetNumberOfValues(num_cells + 1);
    vtkTypeInt64* off = offsets->GetPointer(0);
    for (vtkIdType c = 0; c <= num_cells; ++c) off[c] = m.cell_begin(c);
    cells->SetData(offsets, conn);
  }

  // CellType values are VTK's ids, so a mixed mesh's type array is used as is.
  vtkNew<vtkUnsignedCharArray> types;
  if (m.uniform_type) {
    types->SetNumberOfValues(num_cells);
    std::memset(types->GetPointer(0), static_cast<int>(*m.uniform_type),
                static_cast<std::size_t>(num_cells));
  } else {
    static_assert(sizeof(mesh::CellType) == sizeof(unsigned char), "CellType must be a byte");
    types->SetArray(
        reinterpret_cast<unsigned char*>(const_cast<mesh::CellType*>(m.cell_types.data())),
        num_cells, /*save=*/1);
  }
  grid->SetCells(types, cells);

  vtkNew<vtkUnsignedShortArray> labels;
  labels->SetName(kLabelArray);
  labels->SetArray(const_cast<Label*>(m.labels.data()), num_cells, /*save=*/1);
  // Active scalars, so ParaView colours by label when the file is opened.
  grid->GetCellData()->SetScalars(labels);

  for (const mesh::Attribute& a : m.point_data) grid->GetPointData()->AddArray(wrap_attribute(a));
  for (const mesh::Attribute& a : m.cell_data) grid->GetCellData()->AddArray(wrap_attribute(a));

  vtkNew<vtkCharArray> frame;
  frame->SetName(kFrameArray);
  const std::string record = frame_record(framed.frame());
  for (char c : record) frame->InsertNextValue(c);
  grid->GetFieldData()->AddArray(frame);
  if (!m.label_names.empty()) {
    vtkNew<vtkCharArray> names;
    names->SetName(kLabelNamesArray);
    std::string text;
    for (const auto& [label, name] : m.label_names) {
      text += (text.empty() ? "" : "\n") + std::to_string(label) + "=" + name;
    }
    for (char c : text) names->InsertNextValue(c);
    grid->GetFieldData()->AddArray(names);
  }
  return grid;
}

Status vtk_failure(ErrorCode code, const std::string& what, const std::string& path,
                   const MessageCapture& capture, unsigned long vtk_error_code) {
  std::string message = what + " " + path;
  if (!capture.error().empty()) {
    message += ": " + capture.error();
  } else if (vtk_error_code == vtkErrorCode::OutOfDiskSpaceError) {
    message += ": out of disk space (or over the file size limit)";
  } else if (vtk_error_code != vtkErrorCode::NoError) {
    // (vtkErrorCode's names live in VTK::CommonMisc, which io does not link.)
    message += ": VTK error code " + std::to_string(vtk_error_code);
  } else {
    message += ": VTK reported a failure";
  }
  return Status::error(code, message);
}

// Runs a writer and says whether VTK really wrote the file. Write()'s return value is not
// enough: when the XML writer's stream fails (disk full), it returns 1 and only its
// executive logs the failure, so the error code and the executive are checked too.
template <class Writer>
Status run_writer(Writer* writer, const std::string& path) {
  vtkNew<MessageCapture> capture;
  vtkNew<MessageCapture> executive_capture;  // its messages name pointers: detect only
  watch(writer, capture);
  watch(writer->GetExecutive(), executive_capture);
  const int ok = writer->Write();
  const unsigned long code = writer->GetErrorCode();
  if (ok != 1 || code != vtkErrorCode::NoError || !capture->error().empty() ||
      !executive_capture->error().empty()) {
    return vtk_failure(ErrorCode::kIoError, "cannot write", path, *capture, code);
  }
  return Status::ok();
}

bool supported_type(int vtk_type) { return mesh::is_known_cell_type(vtk_type); }

std::string supported_type_list() {
  std::string out;
  for (const mesh::CellTypeInfo& t : mesh::kCellTypes) {
    out += (out.empty() ? "" : ", ") + std::string(t.name) + " (" + std::to_string(t.vtk_id) + ")";
  }
  return out;
}

// The field data record "voxmesh_frame": chars (ours) or a string (tolerated).
Result<std::optional<image::Convention>> read_frame_record(vtkUnstructuredGrid* grid,
                                                           const std::string& path) {
  vtkFieldData* fd = grid->GetFieldData();
  vtkAbstractArray* array = fd != nullptr ? fd->GetAbstractArray(kFrameArray) : nullptr;
  if (array == nullptr) return std::optional<image::Convention>();
  std::string text;
  if (auto* s = vtkStringArray::SafeDownCast(array)) {
    if (s->GetNumberOfValues() > 0) text = s->GetValue(0);
  } else if (auto* d = vtkDataArray::SafeDownCast(array)) {
    for (vtkIdType i = 0; i < d->GetNumberOfValues() && i < 8; ++i) {
      text += static_cast<char>(d->GetComponent(i / d->GetNumberOfComponents(),
                                                static_cast<int>(i % d->GetNumberOfComponents())));
    }
  }
  const std::optional<image::Convention> frame = parse_frame_record(text);
  if (!frame) {
    return Status::error(ErrorCode::kCorruptFile, path + ": field data '" + kFrameArray + "' is '" +
                                                      text + "'; expected LPS or RAS");
  }
  return std::optional<image::Convention>(frame);
}

// The field data "voxmesh_label_names" back into `names` (lines that do not parse, or
// names a mesh may not hold, are skipped: the names are informative, the labels are not).
void read_label_names(vtkUnstructuredGrid* grid, mesh::LabelNames& names) {
  vtkFieldData* fd = grid->GetFieldData();
  auto* array =
      fd != nullptr ? vtkDataArray::SafeDownCast(fd->GetAbstractArray(kLabelNamesArray)) : nullptr;
  if (array == nullptr || array->GetNumberOfComponents() != 1) return;
  std::string text;
  for (vtkIdType i = 0; i < array->GetNumberOfTuples(); ++i) {
    text += static_cast<char>(array->GetComponent(i, 0));
  }
  std::size_t begin = 0;
  while (begin <= text.size()) {
    std::size_t end = text.find('\n', begin);
    if (end == std::string::npos) end = text.size();
    const std::string line = text.substr(begin, end - begin);
    const std::size_t eq = line.find('=');
    if (eq != std::string::npos && eq > 0 && eq <= 5 &&
        line.find_first_not_of("0123456789") == eq) {
      const long label = std::stol(line.substr(0, eq));
      const std::string name = line.substr(eq + 1);
      if (label <= kMaxLabel && mesh::validate_label_name(name).is_ok()) {
        names[static_cast<Label>(label)] = name;
      }
    }
    begin = end + 1;
  }
}

bool is_floating(int vtk_data_type) {
  return vtk_data_type == VTK_FLOAT || vtk_data_type == VTK_DOUBLE;
}

// Every named numeric array of `data` except `skip`, as attributes of `count` entities:
// floating types as kFloat64, integer types as kInt32 when every value fits, else kFloat64.
void read_attributes(vtkFieldData* data, vtkIdType count, const char* skip,
                     mesh::AttributeSet& out) {
  for (int i = 0; i < data->GetNumberOfArrays(); ++i) {
    vtkDataArray* a = data->GetArray(i);  // null for string and other non-numeric arrays
    if (a == nullptr || a->GetName() == nullptr || a->GetName()[0] == '\0') continue;
    if (skip != nullptr && std::strcmp(a->GetName(), skip) == 0) continue;
    if (a->GetNumberOfTuples() != count || a->GetNumberOfComponents() < 1) continue;
    const int k = a->GetNumberOfComponents();
    const std::size_t n = static_cast<std::size_t>(count) * static_cast<std::size_t>(k);
    bool fits_int32 = !is_floating(a->GetDataType());
    if (auto* i32 = vtkTypeInt32Array::SafeDownCast(a)) {
      const std::int32_t* v = i32->GetPointer(0);
      out.set(mesh::Attribute::int32(a->GetName(), k, std::vector<std::int32_t>(v, v + n)));
      continue;
    }
    if (auto* f64 = vtkDoubleArray::SafeDownCast(a)) {
      const double* v = f64->GetPointer(0);
      out.set(mesh::Attribute::float64(a->GetName(), k, std::vector<double>(v, v + n)));
      continue;
    }
    std::vector<double> values(n);
    for (vtkIdType t = 0; t < count; ++t) {
      for (int c = 0; c < k; ++c) {
        const double v = a->GetComponent(t, c);
        values[static_cast<std::size_t>(t) * k + c] = v;
        fits_int32 = fits_int32 && v >= std::numeric_limits<std::int32_t>::min() &&
                     v <= std::numeric_limits<std::int32_t>::max();
      }
    }
    if (fits_int32) {
      std::vector<std::int32_t> ints(n);
      for (std::size_t j = 0; j < n; ++j) ints[j] = static_cast<std::int32_t>(values[j]);
      out.set(mesh::Attribute::int32(a->GetName(), k, std::move(ints)));
    } else {
      out.set(mesh::Attribute::float64(a->GetName(), k, std::move(values)));
    }
  }
}

// Copies offsets/connectivity of either storage width into the Mesh.
template <class ArrayT>
Status copy_cells(ArrayT* offsets, ArrayT* conn, std::int64_t num_points, mesh::Mesh& m) {
  const vtkIdType num_cells = offsets->GetNumberOfValues() - 1;
  const auto* off = offsets->GetPointer(0);
  const auto* ids = conn->GetPointer(0);
  const vtkIdType conn_size = conn->GetNumberOfValues();
  for (vtkIdType c = 0; c < num_cells; ++c) {
    const int k = mesh::num_cell_nodes(m.cell_types[c]);
    if (off[c + 1] - off[c] != k) {
      return Status::error(ErrorCode::kCorruptFile, "cell " + std::to_string(c) + " has " +
                                                        std::to_string(off[c + 1] - off[c]) +
                                                        " nodes, its type needs " +
                                                        std::to_string(k));
    }
  }
  if (num_cells > 0 && (off[0] != 0 || off[num_cells] != conn_size)) {
    return Status::error(ErrorCode::kCorruptFile, "cell offsets do not span the connectivity");
  }
  m.connectivity.resize(static_cast<std::size_t>(conn_size));
  for (vtkIdType i = 0; i < conn_size; ++i) {
    if (ids[i] < 0 || ids[i] >= num_points) {
      return Status::error(ErrorCode::kCorruptFile,
                           "node id " + std::to_string(ids[i]) + " out of range");
    }
    m.connectivity[i] = static_cast<Index>(ids[i]);
  }
  m.offsets.assign(off, off + num_cells + 1);
  return Status::ok();
}

Result<mesh::Mesh> grid_to_mesh(vtkUnstructuredGrid* grid, const std::string& path) {
  mesh::Mesh m;
  const vtkIdType num_points = grid->GetNumberOfPoints();
  const vtkIdType num_cells = grid->GetNumberOfCells();
  if (num_points > kMaxIndex || num_cells > kMaxIndex) {
    return Status::error(ErrorCode::kTooLarge,
                         path + " has more points or cells than the 32-bit index limit");
  }
  m.points.resize(static_cast<std::size_t>(num_points) * 3);
  if (num_points > 0) {
    vtkDataArray* coords = grid->GetPoints()->GetData();
    if (auto* d = vtkDoubleArray::SafeDownCast(coords)) {
      std::memcpy(m.points.data(), d->GetPointer(0), m.points.size() * sizeof(double));
    } else {  // float points (other writers): convert
      for (vtkIdType p = 0; p < num_points; ++p) coords->GetTuple(p, m.points.data() + 3 * p);
    }
  }

  m.cell_types.resize(static_cast<std::size_t>(num_cells));
  for (vtkIdType c = 0; c < num_cells; ++c) {
    const int t = grid->GetCellType(c);
    if (!supported_type(t)) {
      return Status::error(ErrorCode::kUnsupportedFormat,
                           path + ": cell " + std::to_string(c) + " has VTK type " +
                               std::to_string(t) + "; readable: " + supported_type_list());
    }
    m.cell_types[c] = static_cast<mesh::CellType>(t);
  }
  vtkCellArray* cells = grid->GetCells();
  if (num_cells > 0) {
    Status s = cells->IsStorage64Bit() ? copy_cells(cells->GetOffsetsArray64(),
                                                    cells->GetConnectivityArray64(), num_points, m)
                                       : copy_cells(cells->GetOffsetsArray32(),
                                                    cells->GetConnectivityArray32(), num_points, m);
    if (!s.is_ok()) return Status::error(s.code(), path + ": " + s.message());
  } else {
    m.offsets.assign(1, 0);
  }

  // Labels: ours, else the names meshio gives Gmsh physical tags and MEDIT references.
  vtkCellData* cd = grid->GetCellData();
  vtkDataArray* labels = nullptr;
  const char* label_name = nullptr;
  for (const char* name : {kLabelArray, "gmsh:physical", "medit:ref"}) {
    if ((labels = cd->GetArray(name)) != nullptr) {
      label_name = name;
      break;
    }
  }
  if (labels == nullptr || labels->GetNumberOfComponents() != 1 ||
      labels->GetNumberOfTuples() != num_cells) {
    return Status::error(ErrorCode::kCorruptFile,
                         path +
                             " has no one-component cell array 'label' (or 'gmsh:physical', "
                             "'medit:ref') with one value per cell");
  }
  m.labels.resize(static_cast<std::size_t>(num_cells));
  if (auto* u16 = vtkUnsignedShortArray::SafeDownCast(labels)) {
    std::memcpy(m.labels.data(), u16->GetPointer(0), m.labels.size() * sizeof(Label));
  } else {
    for (vtkIdType c = 0; c < num_cells; ++c) {
      const double v = labels->GetTuple1(c);
      if (!(v >= 0 && v <= kMaxLabel) || v != std::floor(v)) {
        return Status::error(ErrorCode::kCorruptFile,
                             path + ": label of cell " + std::to_string(c) + " (" +
                                 std::to_string(v) + ") is not an integer in [0, 65535]");
      }
      m.labels[c] = static_cast<Label>(v);
    }
  }
  read_attributes(grid->GetPointData(), num_points, nullptr, m.point_data);
  read_attributes(cd, num_cells, label_name, m.cell_data);

  // One type only: the compact uniform storage.
  bool uniform = num_cells > 0;
  for (vtkIdType c = 1; c < num_cells && uniform; ++c) uniform = m.cell_types[c] == m.cell_types[0];
  if (uniform) {
    m.uniform_type = m.cell_types[0];
    m.cell_types.clear();
    m.offsets.clear();
  }
  return m;
}

}  // namespace

Status write_vtk_mesh(const mesh::Mesh& m, const std::string& path, const MeshWriteOptions& options,
                      bool xml) {
  if (m.cell_data.find(kLabelArray) != nullptr) {
    return Status::error(ErrorCode::kInvalidArgument,
                         "cannot write " + path +
                             ": a cell attribute is named 'label', the name of the cell array "
                             "that holds the labels; rename the attribute");
  }
  const FramePoints points(m, options.frame);
  vtkSmartPointer<vtkUnstructuredGrid> grid = wrap_mesh(m, points);
  AtomicFile atomic(path);
  VOXMESH_RETURN_IF_ERROR(atomic.ready());
  if (xml) {
    vtkNew<vtkXMLUnstructuredGridWriter> writer;
    writer->SetInputData(grid);
    writer->SetFileName(atomic.temp_path().c_str());
    writer->SetDataModeToAppended();
    writer->EncodeAppendedDataOff();    // raw bytes: no base64 pass
    writer->SetCompressorTypeToNone();  // zlib costs ~15x the write time (references.md)
    writer->SetHeaderTypeToUInt64();    // block sizes over 4 GiB for big meshes
    VOXMESH_RETURN_IF_ERROR(run_writer(writer.GetPointer(), path));
  } else {
    vtkNew<vtkUnstructuredGridWriter> writer;
    writer->SetInputData(grid);
    writer->SetFileName(atomic.temp_path().c_str());
    writer->SetHeader("voxmesh");  // fixed title: same bytes for the same mesh
    // Legacy 4.2, not VTK 9's default 5.1: .vtk is the format for other programs, and
    // many read only 4.2 (ParaView < 5.8, VisIt, meshio's 5.1 reader lacks uint16 arrays).
    writer->SetFileVersion(vtkDataWriter::VTK_LEGACY_READER_VERSION_4_2);
    if (options.binary) {
      writer->SetFileTypeToBinary();
    } else {
      writer->SetFileTypeToASCII();
    }
    VOXMESH_RETURN_IF_ERROR(run_writer(writer.GetPointer(), path));
  }
  return atomic.commit();
}

namespace {

// True when `path` is a legacy file of version 5.1 whose header lines use sized type
// names VTK 9.1 cannot parse; `out` then holds the file with those names replaced (only
// where they end a header line: the binary data between lines is left alone). The
// translated file must stay under 2 GiB (the reader's string length is an int).
bool legacy_51_with_sized_types(const std::string& path, std::string& out) {
  static constexpr std::pair<const char*, const char*> kNames[] = {
      {" vtktypeint8\n", " signed_char\n"}, {" vtktypeuint8\n", " unsigned_char\n"},
      {" vtktypeint16\n", " short\n"},      {" vtktypeuint16\n", " unsigned_short\n"},
      {" vtktypeint32\n", " int\n"},        {" vtktypeuint32\n", " unsigned_int\n"},
      {" vtktypefloat32\n", " float\n"},    {" vtktypefloat64\n", " double\n"}};
  std::ifstream in(path, std::ios::binary);
  std::string first;
  if (!std::getline(in, first) || first.rfind("# vtk DataFile Version 5.1", 0) != 0) return false;
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  if (size <= 0 || size > (std::streamoff{1} << 30)) return false;
  in.seekg(0);
  out.assign(static_cast<std::size_t>(size), '\0');
  if (!in.read(out.data(), size)) return false;
  bool changed = false;
  for (const auto& [sized, classic] : kNames) {
    const std::size_t len = std::strlen(sized);
    for (std::size_t at = out.find(sized); at != std::string::npos; at = out.find(sized, at)) {
      out.replace(at, len, classic);
      at += std::strlen(classic);
      changed = true;
    }
  }
  if (!changed) out.clear();
  return changed;
}

// meshio's names of the VTK cell types outside our table.
std::string foreign_vtk_type_name(int t) {
  switch (t) {  // names only: the table knows every type we mesh with
    case 1:
      return "vertex";
    case 2:
      return "polyvertex";
    case 3:
      return "line";
    case 4:
      return "polyline";
    case 6:
      return "triangle_strip";
    case 7:
      return "polygon";
    case 8:
      return "pixel";
    case 11:
      return "voxel";
    case 21:
      return "line3";
    case 22:
      return "triangle6";
    case 23:
      return "quad8";
    case 24:
      return "tetra10";
    case 25:
      return "hexahedron20";
    default:
      return "VTK type " + std::to_string(t);
  }
}

// The grid without its cells of types outside the table (counted into `skipped`); the
// same grid when it has none. Points and point data are shared, cell data copied along.
vtkSmartPointer<vtkUnstructuredGrid> without_foreign_cells(
    vtkUnstructuredGrid* grid, std::map<std::string, std::int64_t>& skipped) {
  const vtkIdType n = grid->GetNumberOfCells();
  vtkIdType foreign = 0;
  for (vtkIdType c = 0; c < n; ++c) foreign += !supported_type(grid->GetCellType(c));
  if (foreign == 0) return grid;
  auto kept = vtkSmartPointer<vtkUnstructuredGrid>::New();
  kept->SetPoints(grid->GetPoints());
  kept->GetPointData()->ShallowCopy(grid->GetPointData());
  kept->GetFieldData()->ShallowCopy(grid->GetFieldData());
  kept->Allocate(n - foreign);
  kept->GetCellData()->CopyAllocate(grid->GetCellData(), n - foreign);
  vtkNew<vtkIdList> ids;
  for (vtkIdType c = 0; c < n; ++c) {
    const int t = grid->GetCellType(c);
    if (!supported_type(t)) {
      ++skipped[foreign_vtk_type_name(t)];
      continue;
    }
    grid->GetCellPoints(c, ids);
    const vtkIdType k = kept->InsertNextCell(t, ids);
    kept->GetCellData()->CopyData(grid->GetCellData(), c, k);
  }
  return kept;
}

}  // namespace

Result<mesh::Mesh> read_vtk_mesh(const std::string& path, bool xml,
                                 std::optional<image::Convention>* recorded_frame,
                                 std::map<std::string, std::int64_t>* skipped) {
  vtkNew<MessageCapture> capture;
  vtkNew<MessageCapture> executive_capture;  // failure detection only, as for writers
  vtkUnstructuredGrid* grid = nullptr;
  vtkNew<vtkXMLUnstructuredGridReader> xml_reader;
  vtkNew<vtkUnstructuredGridReader> legacy_reader;
  if (xml) {
    watch(xml_reader, capture);
    if (!xml_reader->CanReadFile(path.c_str())) {
      return Status::error(ErrorCode::kCorruptFile,
                           path + " is not a VTK XML unstructured grid (.vtu) file");
    }
    xml_reader->SetFileName(path.c_str());
    watch(xml_reader->GetExecutive(), executive_capture);
    // The XML parser is created during Update(): hand the reader our observer for it.
    xml_reader->SetParserErrorObserver(capture);
    xml_reader->Update();
    if (xml_reader->GetErrorCode() != 0 || !capture->error().empty() ||
        !executive_capture->error().empty()) {
      return vtk_failure(ErrorCode::kCorruptFile, "cannot read", path, *capture,
                         xml_reader->GetErrorCode());
    }
    grid = xml_reader->GetOutput();
  } else {
    watch(legacy_reader, capture);
    legacy_reader->SetFileName(path.c_str());
    // Legacy 5.1 files of meshio 5 name array types by size ("vtktypeint32"), which VTK
    // 9.1's reader knows only for 64-bit ints: such files are read from memory with those
    // names translated to the classic ones.
    std::string translated;
    if (legacy_51_with_sized_types(path, translated)) {
      legacy_reader->ReadFromInputStringOn();
      legacy_reader->SetInputString(translated.data(), static_cast<int>(translated.size()));
    }
    if (!legacy_reader->IsFileUnstructuredGrid()) {
      return Status::error(ErrorCode::kCorruptFile,
                           path + " is not a VTK legacy unstructured grid file");
    }
    // Every array, whatever section (SCALARS, VECTORS, FIELD, ...) the writer put it in.
    legacy_reader->ReadAllScalarsOn();
    legacy_reader->ReadAllVectorsOn();
    legacy_reader->ReadAllNormalsOn();
    legacy_reader->ReadAllTensorsOn();
    legacy_reader->ReadAllColorScalarsOn();
    legacy_reader->ReadAllTCoordsOn();
    legacy_reader->ReadAllFieldsOn();
    watch(legacy_reader->GetExecutive(), executive_capture);
    legacy_reader->Update();
    if (legacy_reader->GetErrorCode() != 0 || !capture->error().empty() ||
        !executive_capture->error().empty()) {
      return vtk_failure(ErrorCode::kCorruptFile, "cannot read", path, *capture,
                         legacy_reader->GetErrorCode());
    }
    grid = legacy_reader->GetOutput();
  }
  if (grid == nullptr) return Status::error(ErrorCode::kCorruptFile, "cannot read " + path);
  auto frame = read_frame_record(grid, path);
  if (!frame) return frame.status();
  if (recorded_frame != nullptr) *recorded_frame = *frame;
  auto mesh = skipped != nullptr ? grid_to_mesh(without_foreign_cells(grid, *skipped), path)
                                 : grid_to_mesh(grid, path);
  if (mesh) read_label_names(grid, mesh->label_names);
  return mesh;
}

}  // namespace voxmesh::io
