#include "fuzz_support/image_fuzz.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>
#include <zlib.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "voxmesh/image/label_image.h"
#include "voxmesh/io/image_io.h"

#if defined(__SANITIZE_ADDRESS__)
#include <sanitizer/lsan_interface.h>
// A report ends the child with kSanitizerExit, so that the parent tells it from a crash;
// one allocation above 512 MiB (the inputs are a few KiB) is a finding ("allocation-size-
// too-big"), and so is a process above 2 GiB resident.
extern "C" const char* __asan_default_options() {
  return "exitcode=77:max_allocation_size_mb=512:allocator_may_return_null=0:rss_limit_mb=2048";
}
extern "C" const char* __ubsan_default_options() { return "exitcode=77:print_stacktrace=1"; }
#define VOXMESH_FUZZ_ASAN 1
#endif

namespace voxmesh::fuzz {

namespace {

namespace fs = std::filesystem;

// --- deterministic randomness ----------------------------------------------------------

// SplitMix64: tiny, fast and fully determined by its state, so input i is reproducible.
class Rng {
 public:
  explicit Rng(std::uint64_t state) : state_(state) {}
  std::uint64_t next() {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  // Uniform in [0, n); n > 0.
  std::size_t below(std::size_t n) { return static_cast<std::size_t>(next() % n); }
  bool chance(int percent) { return below(100) < static_cast<std::size_t>(percent); }
  template <class T>
  const T& pick(const std::vector<T>& v) {
    return v[below(v.size())];
  }

 private:
  std::uint64_t state_;
};

// --- bytes helpers ----------------------------------------------------------------------

std::string gzip_bytes(const std::string& in) {
  z_stream z{};
  deflateInit2(&z, Z_DEFAULT_COMPRESSION, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY);
  std::string out(deflateBound(&z, in.size()) + 32, '\0');
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(in.data()));
  z.avail_in = static_cast<uInt>(in.size());
  z.next_out = reinterpret_cast<Bytef*>(out.data());
  z.avail_out = static_cast<uInt>(out.size());
  deflate(&z, Z_FINISH);
  out.resize(z.total_out);
  deflateEnd(&z);
  return out;
}

// Inflates gzip or zlib data; false when it is not a complete stream.
bool inflate_bytes(const std::string& in, int window_bits, std::string* out) {
  z_stream z{};
  if (inflateInit2(&z, window_bits) != Z_OK) return false;
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(in.data()));
  z.avail_in = static_cast<uInt>(in.size());
  out->clear();
  char buf[1 << 14];
  int rc = Z_OK;
  while (rc == Z_OK) {
    z.next_out = reinterpret_cast<Bytef*>(buf);
    z.avail_out = sizeof buf;
    rc = inflate(&z, Z_NO_FLUSH);
    out->append(buf, sizeof buf - z.avail_out);
    if (out->size() > (1u << 24)) break;
  }
  inflateEnd(&z);
  return rc == Z_STREAM_END;
}

std::string zlib_bytes(const std::string& in) {
  uLongf n = compressBound(static_cast<uLong>(in.size()));
  std::string out(n, '\0');
  compress2(reinterpret_cast<Bytef*>(out.data()), &n, reinterpret_cast<const Bytef*>(in.data()),
            static_cast<uLong>(in.size()), Z_DEFAULT_COMPRESSION);
  out.resize(n);
  return out;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

void put_u16be(std::string* s, unsigned v) {
  s->push_back(static_cast<char>((v >> 8) & 0xff));
  s->push_back(static_cast<char>(v & 0xff));
}

template <class T>
void put_le(std::string* s, T v) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  s->append(b, sizeof(T));
}

template <class T>
void put_be(std::string* s, T v) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  std::reverse(b, b + sizeof(T));
  s->append(b, sizeof(T));
}

// --- seeds ------------------------------------------------------------------------------

constexpr int kNx = 4, kNy = 3, kNz = 2, kNvox = kNx * kNy * kNz;

int label_at(int i) { return (i * 7) % 5; }  // 0..4, every label present

image::LabelImage seed_image(bool wide, bool oblique) {
  Eigen::Matrix3d dir = Eigen::Matrix3d::Identity();
  if (oblique) dir = Eigen::AngleAxisd(0.5, Eigen::Vector3d(1, 2, 3).normalized()).matrix();
  auto g = image::ImageGeometry::create({kNx, kNy, kNz}, Eigen::Vector3d(0.5, 1.0, 2.5),
                                        Eigen::Vector3d(-10.0, 20.0, 5.5), dir);
  std::vector<Label> labels(kNvox);
  for (int i = 0; i < kNvox; ++i) labels[i] = static_cast<Label>(label_at(i) + (wide ? 300 : 0));
  return image::LabelImage(std::move(g).value(), std::move(labels));
}

// Writes `image` as `name` with our own writer into a scratch directory and collects
// every file the writer produced (header and companions).
FuzzCase written_case(const std::string& family, const image::LabelImage& image,
                      const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("voxmesh_fuzz_seed_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  FuzzCase c;
  c.family = family;
  c.main = name;
  if (io::write_label_image(image, (dir / name).string())) {
    for (const auto& e : fs::directory_iterator(dir)) {
      c.files[e.path().filename().string()] = slurp(e.path());
    }
  }
  fs::remove_all(dir);
  return c;
}

std::string nrrd_header(const std::string& type, const std::string& encoding,
                        const std::string& endian, const std::string& extra) {
  return "NRRD0004\n# hand-made fuzz seed\ntype: " + type +
         "\ndimension: 3\nspace: left-posterior-superior\nsizes: 4 3 2\n"
         "space directions: (0,1.5,0) (-2,0,0) (0,0,0.5)\nkinds: domain domain domain\n" +
         (endian.empty() ? "" : "endian: " + endian + "\n") + "encoding: " + encoding +
         "\nspace origin: (10,-20,30.5)\n" + extra;
}

std::string meta_header(const std::string& type, bool compressed, const std::string& data_file,
                        const std::string& extra) {
  return "ObjectType = Image\nNDims = 3\nBinaryData = True\nBinaryDataByteOrderMSB = False\n"
         "CompressedData = " +
         std::string(compressed ? "True" : "False") +
         "\nTransformMatrix = 0 1 0 -1 0 0 0 0 1\nOffset = 1 2 3\nCenterOfRotation = 0 0 0\n"
         "AnatomicalOrientation = RAI\nElementSpacing = 0.5 1 2\nDimSize = 4 3 2\n" +
         extra + "ElementType = " + type + "\nElementDataFile = " + data_file + "\n";
}

// A Vista image file as vgrid/MIA write it: a text attribute list, a form feed, then the
// binary data (big-endian).
std::string vista_file(const std::string& repn, const std::string& data, const std::string& extra) {
  return "V-data 2 {\n\timage: image {\n\t\tdata: 0\n\t\tlength: " + std::to_string(data.size()) +
         "\n\t\tnbands: 2\n\t\tnrows: 3\n\t\tncolumns: 4\n\t\trepn: " + repn +
         "\n\t\tvoxel: \"0.5 1 2\"\n" + extra + "\t}\n}\n\f\n" + data;
}

// A NIfTI-1 single-file header (348 bytes + 4-byte extender) by field offsets.
std::string nifti_header(short datatype, short bitpix, float slope, short qform, short sform) {
  std::string h(352, '\0');
  auto i32 = [&](int at, std::int32_t v) { std::memcpy(&h[at], &v, 4); };
  auto i16 = [&](int at, std::int16_t v) { std::memcpy(&h[at], &v, 2); };
  auto f32 = [&](int at, float v) { std::memcpy(&h[at], &v, 4); };
  i32(0, 348);
  const std::int16_t dim[8] = {3, kNx, kNy, kNz, 1, 1, 1, 1};
  for (int d = 0; d < 8; ++d) i16(40 + 2 * d, dim[d]);
  i16(70, datatype);
  i16(72, bitpix);
  const float pixdim[8] = {-1, 0.5f, 1, 2, 1, 0, 0, 0};
  for (int d = 0; d < 8; ++d) f32(76 + 4 * d, pixdim[d]);
  f32(108, 352);
  f32(112, slope);
  f32(116, 0);
  h[123] = 10;  // xyzt_units: mm, s
  i16(252, qform);
  i16(254, sform);
  f32(256, 0);
  f32(260, 0);
  f32(264, 0.70710678f);
  f32(268, 10);
  f32(272, -20);
  f32(276, 30);
  const float srow[12] = {0, -1, 0, 12, 0.5f, 0, 0, -18, 0, 0, 2, 30};
  for (int k = 0; k < 12; ++k) f32(280 + 4 * k, srow[k]);
  std::memcpy(&h[344], "n+1\0", 4);
  return h;
}

}  // namespace

std::vector<FuzzCase> make_seed_cases() {
  std::vector<FuzzCase> seeds;
  const image::LabelImage narrow = seed_image(false, false);
  const image::LabelImage wide = seed_image(true, true);
  struct Written {
    const char* family;
    const char* name;
  };
  for (const Written& w :
       {Written{"nii", "s.nii"}, Written{"nii-gz", "s.nii.gz"}, Written{"hdr-img", "s.hdr"},
        Written{"nrrd-gzip", "s.nrrd"}, Written{"nhdr-raw", "s.nhdr"}, Written{"mha-zlib", "s.mha"},
        Written{"mhd-raw", "s.mhd"}, Written{"vista", "s.v"}}) {
    seeds.push_back(written_case(std::string(w.family) + "-u8", narrow, w.name));
    seeds.push_back(written_case(std::string(w.family) + "-u16-oblique", wide, w.name));
  }

  // Hand-made: voxel types, byte orders and layouts our writers never produce.
  std::string be16, le_f32, be_f32, be_f64, text, bits;
  for (int i = 0; i < kNvox; ++i) {
    put_u16be(&be16, static_cast<unsigned>(label_at(i)));
    put_le<float>(&le_f32, static_cast<float>(label_at(i)));
    put_be<float>(&be_f32, static_cast<float>(label_at(i)));
    put_be<double>(&be_f64, static_cast<double>(label_at(i)));
    text += std::to_string(label_at(i)) + (i % kNx == kNx - 1 ? "\n" : " ");
  }
  for (int i = 0; i < kNvox; i += 8) {
    unsigned char b = 0;
    for (int k = 0; k < 8 && i + k < kNvox; ++k) b |= (label_at(i + k) & 1) << k;
    bits.push_back(static_cast<char>(b));
  }
  seeds.push_back({"nrrd-raw-be-short",
                   "s.nrrd",
                   {{"s.nrrd", nrrd_header("short", "raw", "big", "") + "\n" + be16}}});
  seeds.push_back({"nrrd-ascii-float",
                   "s.nrrd",
                   {{"s.nrrd", nrrd_header("float", "ascii", "", "") + "\n" + text}}});
  seeds.push_back(
      {"nrrd-gzip-float",
       "s.nrrd",
       {{"s.nrrd", nrrd_header("float", "gzip", "little", "") + "\n" + gzip_bytes(le_f32)}}});
  seeds.push_back(
      {"nhdr-detached-be",
       "s.nhdr",
       {{"s.nhdr", nrrd_header("ushort", "raw", "big", "byte skip: 0\ndata file: s.raw\n")},
        {"s.raw", be16}}});
  seeds.push_back(
      {"nhdr-slice-list",
       "s.nhdr",
       {{"s.nhdr", nrrd_header("ushort", "raw", "big", "data file: LIST 2\ns0.raw\ns1.raw\n")},
        {"s0.raw", be16.substr(0, 24)},
        {"s1.raw", be16.substr(24)}}});
  seeds.push_back({"nhdr-slice-pattern",
                   "s.nhdr",
                   {{"s.nhdr", nrrd_header("ushort", "raw", "big", "data file: s%d.raw 0 1 1 2\n")},
                    {"s0.raw", be16.substr(0, 24)},
                    {"s1.raw", be16.substr(24)}}});
  seeds.push_back({"mha-float-local",
                   "s.mha",
                   {{"s.mha", meta_header("MET_FLOAT", false, "LOCAL", "") + le_f32}}});
  seeds.push_back({"mha-zlib-float",
                   "s.mha",
                   {{"s.mha", meta_header("MET_FLOAT", true, "LOCAL",
                                          "CompressedDataSize = " +
                                              std::to_string(zlib_bytes(le_f32).size()) + "\n") +
                                  zlib_bytes(le_f32)}}});
  {
    std::string u8(kNvox, '\0');
    for (int i = 0; i < kNvox; ++i) u8[i] = static_cast<char>(label_at(i));
    seeds.push_back({"mhd-slice-list",
                     "s.mhd",
                     {{"s.mhd", meta_header("MET_UCHAR", false, "LIST 2D\ns0.raw\ns1.raw", "")},
                      {"s0.raw", u8.substr(0, 12)},
                      {"s1.raw", u8.substr(12)}}});
    seeds.push_back({"mhd-slice-pattern",
                     "s.mhd",
                     {{"s.mhd", meta_header("MET_UCHAR", false, "s%d.raw 0 1 1", "")},
                      {"s0.raw", u8.substr(0, 12)},
                      {"s1.raw", u8.substr(12)}}});
    seeds.push_back({"mhd-headersize",
                     "s.mhd",
                     {{"s.mhd", meta_header("MET_UCHAR", false, "s.raw", "HeaderSize = 5\n")},
                      {"s.raw", "HEAD!" + u8}}});
  }
  seeds.push_back({"vista-short-unsigned",
                   "s.v",
                   {{"s.v", vista_file("short", be16, "\t\trepn-unsigned: 1\n")}}});
  seeds.push_back({"vista-float", "s.v", {{"s.v", vista_file("float", be_f32, "")}}});
  seeds.push_back({"vista-double-origin",
                   "s.v",
                   {{"s.v", vista_file("double", be_f64,
                                       "\t\tvoxmesh_origin: \"1 2 3\"\n\t\tvoxmesh_direction: "
                                       "\"0 1 0 -1 0 0 0 0 1\"\n")}}});
  seeds.push_back({"vista-bit", "s.v", {{"s.v", vista_file("bit", bits, "")}}});
  seeds.push_back(
      {"nii-float-slope-sform", "s.nii", {{"s.nii", nifti_header(16, 32, 1.0f, 1, 2) + le_f32}}});
  {
    std::string le16;
    for (int i = 0; i < kNvox; ++i)
      put_le<std::int16_t>(&le16, static_cast<std::int16_t>(label_at(i)));
    seeds.push_back(
        {"nii-short-qform-only", "s.nii", {{"s.nii", nifti_header(4, 16, 0, 1, 0) + le16}}});
    seeds.push_back(
        {"nii-short-no-codes", "s.nii", {{"s.nii", nifti_header(4, 16, 0, 0, 0) + le16}}});
  }
  seeds.erase(std::remove_if(seeds.begin(), seeds.end(),
                             [](const FuzzCase& c) { return c.files.count(c.main) == 0; }),
              seeds.end());
  return seeds;
}

// --- mutations ----------------------------------------------------------------------------

namespace {

const std::vector<std::string> kNumbers = {"0",
                                           "-1",
                                           "1",
                                           "2",
                                           "-0",
                                           "nan",
                                           "NaN",
                                           "-nan",
                                           "inf",
                                           "-inf",
                                           "Inf",
                                           "1e308",
                                           "1e400",
                                           "-1e308",
                                           "1e-320",
                                           "4294967295",
                                           "4294967296",
                                           "2147483647",
                                           "2147483648",
                                           "-2147483648",
                                           "9223372036854775807",
                                           "18446744073709551616",
                                           "65535",
                                           "65536",
                                           "32767",
                                           "1e9",
                                           "100000",
                                           "0.0000001",
                                           "",
                                           "3.5",
                                           "0x10",
                                           "1,2",
                                           "--1",
                                           "1e",
                                           "255",
                                           "256",
                                           "999999999999999999999999999999"};

// Values that make sense for some key of some format: swapping them in takes the readers
// down paths the seeds do not (other types, encodings, byte orders, layouts).
const std::vector<std::string> kWords = {
    // NRRD
    "uchar", "signed char", "short", "ushort", "int", "uint", "longlong", "ulonglong", "float",
    "double", "block", "raw", "ascii", "text", "hex", "gzip", "bzip2", "zrl", "big", "little",
    "LIST", "LIST 3", "s%d.raw 0 5 1", "s%d.raw 0 1000000000 1", "s%d.raw 5 0 -1", "s%d.raw 0 1 0",
    "/dev/null", "s.raw", "(nan,0,0) (0,1,0) (0,0,1)", "(1,0,0) (1,0,0) (0,0,1)", "none",
    "(0,0,0) (0,0,0) (0,0,0)", "(1e308,1e308,1e308)", "right-anterior-superior", "3D-right-handed",
    "scanner-xyz", "RGB-color", "vector", "space", "cell", "???",
    // MetaImage
    "MET_UCHAR", "MET_CHAR", "MET_SHORT", "MET_USHORT", "MET_INT", "MET_UINT", "MET_LONG",
    "MET_ULONG", "MET_LONG_LONG", "MET_ULONG_LONG", "MET_FLOAT", "MET_DOUBLE", "MET_STRING",
    "MET_NONE", "MET_OTHER", "MET_UCHAR_ARRAY", "LOCAL", "LIST 2D", "LIST 3D", "LIST 1D", "True",
    "False", "nan nan nan", "0 0 0", "1 1", "-1 -1 -1 -1", "1 0 0 0 1 0 0 0", "0 0 0 0 0 0 0 0 0",
    "RAI", "LPS", "XYZ", "Image", "Mesh",
    // Vista
    "bit", "ubyte", "sbyte", "long", "complex", "image", "graph", "\"1 1 1\"", "\"nan 1 1\"",
    "\"0 1 1\"", "\"1 1\"", "\"1 2 3 4\"", "\"\"", "\"-1 -1 -1\"", "{", "}",
    "\"1 0 0 0 1 0 0 0 0\"", "\"1 0 0 0 1 0 0 0 1 1\""};

const std::vector<std::string> kLines = {"encoding: raw",
                                         "encoding: gzip",
                                         "encoding: ascii",
                                         "endian: big",
                                         "endian: little",
                                         "type: double",
                                         "dimension: 4",
                                         "dimension: 1",
                                         "sizes: 4 3 2 1",
                                         "sizes: 0 0 0",
                                         "sizes: 1000000000 1000000000 1000000000",
                                         "sizes: 2147483647 2 2",
                                         "data file: s.raw",
                                         "data file: LIST",
                                         "data file: /dev/zero",
                                         "byte skip: -1",
                                         "byte skip: 99999999",
                                         "line skip: 3",
                                         "space dimension: 3",
                                         "space dimension: 2",
                                         "space directions: none (1,0,0) (0,1,0)",
                                         "spacings: 1 nan 1",
                                         "axis mins: 0 0 0",
                                         "measurement frame: (1,0,0) (0,1,0) (0,0,1)",
                                         "kinds: 3-color domain domain",
                                         "space units: \"mm\" \"mm\" \"mm\"",
                                         "NDims = 4",
                                         "NDims = 2",
                                         "NDims = 100",
                                         "DimSize = 1000000 1000000 1000000",
                                         "DimSize = 0 3 2",
                                         "ElementNumberOfChannels = 3",
                                         "ElementNumberOfChannels = -1",
                                         "ElementSpacing = 0 0 0",
                                         "ElementSize = 1 1 1",
                                         "HeaderSize = -1",
                                         "HeaderSize = 100000",
                                         "CompressedData = True",
                                         "CompressedDataSize = 3",
                                         "CompressedDataSize = 99999999999",
                                         "BinaryData = False",
                                         "BinaryDataByteOrderMSB = True",
                                         "ElementByteOrderMSB = True",
                                         "ElementDataFile = LOCAL",
                                         "ElementDataFile = s.raw",
                                         "ElementDataFile = s%d.raw 0 1000000000 1",
                                         "ElementDataFile = LIST 4D",
                                         "TransformMatrix = nan 0 0 0 1 0 0 0 1",
                                         "Offset = inf 0 0",
                                         "ElementMin = 0",
                                         "ElementMax = 65535",
                                         "ElementType = MET_DOUBLE",
                                         "\t\tnbands: 1000000",
                                         "\t\tnrows: -1",
                                         "\t\tncolumns: 0",
                                         "\t\tdata: 99999",
                                         "\t\tlength: -5",
                                         "\t\tlength: 2147483647",
                                         "\t\trepn: double",
                                         "\t\tnframes: 2",
                                         "\t\tncomponents: 3",
                                         "\t\tvoxel: \"nan nan nan\"",
                                         "\t\trepn-unsigned: true",
                                         "\timage: image {",
                                         "\tgraph: graph {",
                                         "\t}",
                                         "}",
                                         "V-data 2 {",
                                         "\t\tvoxmesh_direction: \"0 0 0 0 0 0 0 0 0\"",
                                         "\t\tvoxmesh_origin: \"inf 0 0\""};

bool is_number_char(char c) {
  return (c >= '0' && c <= '9') || c == '.' || c == '-' || c == '+' || c == 'e' || c == 'E';
}

// Byte ranges of the number tokens in [begin, end) of `s`.
std::vector<std::pair<std::size_t, std::size_t>> number_tokens(const std::string& s,
                                                               std::size_t end) {
  std::vector<std::pair<std::size_t, std::size_t>> out;
  std::size_t i = 0;
  while (i < end) {
    if ((s[i] >= '0' && s[i] <= '9') ||
        ((s[i] == '-' || s[i] == '.') && i + 1 < end && s[i + 1] >= '0' && s[i + 1] <= '9')) {
      std::size_t j = i;
      while (j < end && is_number_char(s[j])) ++j;
      out.emplace_back(i, j);
      i = j;
    } else {
      ++i;
    }
  }
  return out;
}

// Where the text header of `name`'s bytes ends (its whole size for a header-only file);
// 0 for binary files (NIfTI, raw data).
std::size_t text_header_end(const std::string& name, const std::string& s) {
  const std::string ext = name.substr(name.find('.'));
  if (ext == ".nrrd") {
    const std::size_t p = s.find("\n\n");
    return p == std::string::npos ? s.size() : p + 1;
  }
  if (ext == ".nhdr" || ext == ".mhd") return s.size();
  if (ext == ".mha") {
    const std::size_t p = s.find("ElementDataFile");
    if (p == std::string::npos) return s.size();
    const std::size_t nl = s.find('\n', p);
    return nl == std::string::npos ? s.size() : nl + 1;
  }
  if (ext == ".v") {
    const std::size_t p = s.find('\f');
    return p == std::string::npos ? s.size() : p;
  }
  return 0;
}

void mutate_number(Rng& rng, std::string* s, std::size_t end) {
  const auto tokens = number_tokens(*s, end);
  if (tokens.empty()) return;
  const auto [b, e] = tokens[rng.below(tokens.size())];
  std::string v = rng.pick(kNumbers);
  if (rng.chance(15)) v = std::to_string(static_cast<std::int64_t>(rng.next() % 2000) - 1000);
  s->replace(b, e - b, v);
}

// Replaces the value after "key:" / "key =" on a random line by a dictionary word.
void mutate_value(Rng& rng, std::string* s, std::size_t end) {
  std::vector<std::size_t> seps;
  for (std::size_t i = 0; i < end; ++i) {
    if ((*s)[i] == ':' || (*s)[i] == '=') seps.push_back(i);
  }
  if (seps.empty()) return;
  const std::size_t at = seps[rng.below(seps.size())] + 1;
  std::size_t stop = s->find('\n', at);
  if (stop == std::string::npos || stop > end) stop = end;
  s->replace(at, stop - at, " " + rng.pick(kWords));
}

// Line operations on the header text [0, end): delete, duplicate, swap, insert.
void mutate_lines(Rng& rng, std::string* s, std::size_t end) {
  std::vector<std::string> lines;
  std::size_t start = 0;
  while (start < end) {
    std::size_t nl = s->find('\n', start);
    if (nl == std::string::npos || nl >= end) nl = end - 1;
    lines.push_back(s->substr(start, nl + 1 - start));
    start = nl + 1;
  }
  if (lines.empty()) return;
  const std::size_t a = rng.below(lines.size());
  const std::size_t b = rng.below(lines.size());
  switch (rng.below(4)) {
    case 0:
      if (a > 0 || rng.chance(20)) lines.erase(lines.begin() + static_cast<long>(a));
      break;
    case 1:
      lines.insert(lines.begin() + static_cast<long>(a), lines[a]);
      break;
    case 2:
      std::swap(lines[a], lines[b]);
      break;
    default:
      lines.insert(lines.begin() + static_cast<long>(a), rng.pick(kLines) + "\n");
  }
  std::string text;
  for (const auto& l : lines) text += l;
  s->replace(0, end, text);
}

// NIfTI-1 header fields by offset: int32, int16, float32 (count elements each).
struct Field {
  int offset;
  char type;  // 'i' int32, 's' int16, 'f' float32, 'c' char
  int count;
};
const Field kNiftiFields[] = {
    {0, 'i', 1},   {32, 'i', 1},  {39, 'c', 1},   {40, 's', 8},  {56, 'f', 3},  {68, 's', 1},
    {70, 's', 1},  {72, 's', 1},  {74, 's', 1},   {76, 'f', 8},  {108, 'f', 1}, {112, 'f', 1},
    {116, 'f', 1}, {120, 's', 1}, {122, 'c', 1},  {123, 'c', 1}, {124, 'f', 1}, {128, 'f', 1},
    {132, 'f', 1}, {136, 'f', 1}, {140, 'i', 1},  {144, 'i', 1}, {252, 's', 1}, {254, 's', 1},
    {256, 'f', 3}, {268, 'f', 3}, {280, 'f', 12}, {344, 'c', 4}, {348, 'c', 4}};

void mutate_nifti_field(Rng& rng, std::string* s) {
  if (s->size() < 352) return;
  const Field& f = kNiftiFields[rng.below(sizeof kNiftiFields / sizeof kNiftiFields[0])];
  const int width = f.type == 's' ? 2 : f.type == 'c' ? 1 : 4;
  const int at = f.offset + width * static_cast<int>(rng.below(static_cast<std::size_t>(f.count)));
  char* p = &(*s)[static_cast<std::size_t>(at)];
  if (f.type == 'f') {
    static const float kFloats[] = {0.f,    -0.f,  1.f,     -1.f,    2.f,     0.5f,   1e-30f,
                                    1e30f,  3e38f, -3e38f,  1e-45f,  348.f,   352.f,  1e9f,
                                    -352.f, 4e9f,  0.7071f, 1.0001f, 65535.f, 0.0001f};
    float v = kFloats[rng.below(sizeof kFloats / sizeof kFloats[0])];
    switch (rng.below(6)) {
      case 0:
        v = std::numeric_limits<float>::quiet_NaN();
        break;
      case 1:
        v = rng.chance(50) ? std::numeric_limits<float>::infinity()
                           : -std::numeric_limits<float>::infinity();
        break;
      default:
        break;
    }
    std::memcpy(p, &v, 4);
  } else if (f.type == 'i') {
    static const std::int32_t kInts[] = {0,          -1,  1, 348,        540,
                                         0x5c010000, 352, 2, 2147483647, -2147483647 - 1};
    const std::int32_t v = kInts[rng.below(sizeof kInts / sizeof kInts[0])];
    std::memcpy(p, &v, 4);
  } else if (f.type == 's') {
    static const std::int16_t kShorts[] = {0,    -1,   1,    2,    3,     4,      5,   7,
                                           8,    16,   32,   64,   128,   256,    512, 768,
                                           1024, 1280, 1536, 2304, 32767, -32768, 6,   1792};
    const std::int16_t v = kShorts[rng.below(sizeof kShorts / sizeof kShorts[0])];
    std::memcpy(p, &v, 2);
  } else {
    static const char kChars[] = {'\0', 'n', '+', '1', '2', 'i', 'r', '\x7f', '\xff', ' '};
    *p = kChars[rng.below(sizeof kChars)];
  }
}

// Byte-level operations anywhere in `s`.
void mutate_bytes(Rng& rng, std::string* s, std::size_t header_end) {
  if (s->empty()) {
    s->push_back(static_cast<char>(rng.next()));
    return;
  }
  const std::size_t n = s->size();
  switch (rng.below(7)) {
    case 0:  // flip one bit
      (*s)[rng.below(n)] ^= static_cast<char>(1u << rng.below(8));
      break;
    case 1: {  // an interesting byte
      static const char kBytes[] = {'\0', '\xff', '\n', '\r', ' ', ':', '=',    '{', '}',
                                    '"',  '\f',   '(',  ')',  ',', '%', '\x80', '9'};
      (*s)[rng.below(n)] = kBytes[rng.below(sizeof kBytes)];
      break;
    }
    case 2: {  // truncation: at a length class
      const std::size_t cuts[] = {0,
                                  1,
                                  4,
                                  header_end / 2,
                                  header_end > 0 ? header_end - 1 : 0,
                                  header_end,
                                  header_end + 1,
                                  (header_end + n) / 2,
                                  n - 1,
                                  rng.below(n)};
      s->resize(std::min(n, cuts[rng.below(sizeof cuts / sizeof cuts[0])]));
      break;
    }
    case 3: {  // delete a range
      const std::size_t at = rng.below(n);
      s->erase(at, 1 + rng.below(std::min<std::size_t>(64, n - at)));
      break;
    }
    case 4: {  // duplicate a range
      const std::size_t at = rng.below(n);
      const std::size_t len = 1 + rng.below(std::min<std::size_t>(64, n - at));
      s->insert(at, s->substr(at, len));
      break;
    }
    case 5: {  // data longer: append bytes
      const std::size_t extra = 1 + rng.below(rng.chance(20) ? 4096 : 16);
      s->append(extra, static_cast<char>(rng.chance(50) ? 0 : rng.next()));
      break;
    }
    default: {  // random bytes overwritten
      const std::size_t at = rng.below(n);
      const std::size_t len = 1 + rng.below(std::min<std::size_t>(8, n - at));
      for (std::size_t k = 0; k < len; ++k) (*s)[at + k] = static_cast<char>(rng.next());
    }
  }
}

// One mutation of one file. Gzipped NIfTI is mutated inside its compression most of the
// time (so its header fields are reached) and recompressed.
void mutate_file(Rng& rng, const std::string& name, std::string* s) {
  const bool gz = name.size() > 3 && name.compare(name.size() - 3, 3, ".gz") == 0;
  std::string inner;
  if (gz && rng.chance(80) && inflate_bytes(*s, 15 + 16, &inner)) {
    mutate_file(rng, name.substr(0, name.size() - 3), &inner);
    *s = gzip_bytes(inner);
    return;
  }
  const std::string ext = name.substr(name.find('.'));
  const std::size_t header_end = text_header_end(name, *s);
  if (header_end > 0) {
    const std::size_t op = rng.below(10);
    if (op < 3) return mutate_number(rng, s, header_end);
    if (op < 5) return mutate_value(rng, s, header_end);
    if (op < 7) return mutate_lines(rng, s, header_end);
    return mutate_bytes(rng, s, header_end);
  }
  if ((ext == ".nii" || ext == ".hdr") && rng.chance(70)) return mutate_nifti_field(rng, s);
  mutate_bytes(rng, s, ext == ".nii" ? 352 : 0);
}

}  // namespace

FuzzCase make_input(const std::vector<FuzzCase>& seeds, std::uint64_t seed, std::int64_t index) {
  Rng rng(seed * 0x100000001B3ull ^ static_cast<std::uint64_t>(index) * 0x9E3779B97F4A7C15ull);
  rng.next();
  FuzzCase c = seeds[rng.below(seeds.size())];
  const int mutations = 1 + static_cast<int>(rng.below(3)) + (rng.chance(25) ? 3 : 0);
  for (int m = 0; m < mutations; ++m) {
    // The header file most of the time; a companion (data, slices) otherwise.
    auto it = c.files.find(c.main);
    if (c.files.size() > 1 && rng.chance(30)) {
      it = c.files.begin();
      std::advance(it, static_cast<long>(rng.below(c.files.size())));
    }
    mutate_file(rng, it->first, &it->second);
  }
  // Now and then a companion file is missing altogether.
  if (c.files.size() > 1 && rng.chance(3)) {
    auto it = c.files.begin();
    std::advance(it, static_cast<long>(rng.below(c.files.size())));
    if (it->first != c.main) c.files.erase(it);
  }
  return c;
}

// --- running ------------------------------------------------------------------------------

ReadVerdict read_case_files(const std::string& dir, const std::string& main_file) {
  ReadVerdict v;
  try {
    auto image = io::read_label_image(dir + "/" + main_file);
    if (!image) {
      const std::string& m = image.status().message();
      v.outcome = Outcome::kStatus;
      if (m.empty() || m.find('\n') != std::string::npos || m.find('\r') != std::string::npos) {
        v.outcome = Outcome::kFinding;
        v.detail = "bad-status: error message is empty or not one line: \"" + m + "\"";
      }
      return v;
    }
    const auto& g = image->geometry();
    const bool finite = g.spacing().allFinite() && g.origin().allFinite() &&
                        g.direction().allFinite() && (g.spacing().array() > 0).all();
    if (!finite || image->num_voxels() != g.num_voxels() ||
        static_cast<std::int64_t>(image->labels().size()) != g.num_voxels() ||
        g.num_voxels() <= 0) {
      v.outcome = Outcome::kFinding;
      std::ostringstream os;
      os << "bad-image: " << g.size()[0] << "x" << g.size()[1] << "x" << g.size()[2] << " spacing "
         << g.spacing().transpose() << " origin " << g.origin().transpose() << " labels "
         << image->labels().size();
      v.detail = os.str();
      return v;
    }
    v.outcome = Outcome::kImage;
  } catch (const std::exception& e) {
    v.outcome = Outcome::kFinding;
    v.detail = std::string("exception: ") + e.what();
  } catch (...) {
    v.outcome = Outcome::kFinding;
    v.detail = "exception: (not a std::exception)";
  }
  return v;
}

namespace {

// Shared between the parent and the fork-server child.
struct Shared {
  std::int64_t current;  // input being read (-1: none)
  std::int64_t done;     // inputs finished by the child
  std::int64_t images;
  std::int64_t statuses;
  int stop;  // set by the child when the time budget ran out
};

void write_case(const std::string& dir, const FuzzCase& c) {
  for (const auto& [name, bytes] : c.files) {
    std::ofstream out(dir + "/" + name, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  }
}

void clear_dir(const std::string& dir) {
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) fs::remove_all(e.path(), ec);
}

std::string first_report_lines(const std::string& stderr_path) {
  std::ifstream in(stderr_path);
  std::string line, out;
  int taken = 0;
  while (std::getline(in, line) && taken < 6) {
    if (out.empty() && line.find("ERROR") == std::string::npos &&
        line.find("runtime error") == std::string::npos && line.find("#0") == std::string::npos &&
        line.find("#1") == std::string::npos)
      continue;
    out += (out.empty() ? "" : " | ") + line;
    ++taken;
  }
  if (out.empty()) {
    std::ifstream again(stderr_path);
    std::getline(again, out);
  }
  return out.substr(0, 800);
}

void redirect(int fd, const std::string& path, int flags) {
  const int f = ::open(path.c_str(), flags, 0644);
  if (f >= 0) {
    ::dup2(f, fd);
    ::close(f);
  }
}

// Limits for a child: no core files; outside ASan (which needs its huge virtual mappings)
// a 4 GiB address-space cap turns a runaway allocation into bad_alloc.
void limit_child() {
  rlimit core{0, 0};
  setrlimit(RLIMIT_CORE, &core);
#if !defined(VOXMESH_FUZZ_ASAN)
  rlimit as{std::uint64_t{4} << 30, std::uint64_t{4} << 30};
  setrlimit(RLIMIT_AS, &as);
#endif
}

std::string describe_death(int status, const std::string& stderr_path, std::string* kind) {
  if (WIFSIGNALED(status)) {
    const int sig = WTERMSIG(status);
    *kind = sig == SIGALRM ? "hang" : "crash";
    return std::string("signal ") + std::to_string(sig) + " (" + strsignal(sig) + ") " +
           first_report_lines(stderr_path);
  }
  const int code = WEXITSTATUS(status);
  *kind = code == kSanitizerExit ? "sanitizer" : "crash";
  return "exit code " + std::to_string(code) + ": " + first_report_lines(stderr_path);
}

std::string save_case(const std::string& findings_dir, const FuzzCase& c, std::int64_t index,
                      const std::string& kind, const std::string& detail) {
  if (findings_dir.empty()) return "";
  const fs::path dir =
      fs::path(findings_dir) / (kind + "-" + c.family + "-" + std::to_string(index));
  std::error_code ec;
  fs::create_directories(dir, ec);
  write_case(dir.string(), c);
  std::ofstream(dir / "FINDING.txt")
      << "input " << index << " (" << c.family << "): main file " << c.main << "\n"
      << kind << ": " << detail << "\n";
  return dir.string();
}

}  // namespace

std::string FuzzSummary::brief() const {
  std::ostringstream os;
  os.precision(4);
  os << "inputs " << inputs << ", images " << images << ", statuses " << statuses << ", findings "
     << findings.size() << ", " << seconds << " s, "
     << (seconds > 0 ? static_cast<double>(inputs) / seconds : 0.0) << " inputs/s, corpus "
     << seed_cases << " seed cases (" << seed_bytes << " bytes), child processes " << restarts;
  return os.str();
}

FuzzSummary run_fuzz(const FuzzOptions& options) {
  FuzzSummary summary;
  const std::vector<FuzzCase> seeds = make_seed_cases();
  summary.seed_cases = seeds.size();
  for (const auto& s : seeds)
    for (const auto& [name, bytes] : s.files)
      summary.seed_bytes += static_cast<std::int64_t>(bytes.size());
  if (seeds.empty()) return summary;

  const std::string work =
      options.work_dir.empty()
          ? (fs::temp_directory_path() / ("voxmesh_fuzz_" + std::to_string(::getpid()))).string()
          : options.work_dir;
  const std::string input_dir = work + "/input";
  const std::string stderr_path = work + "/child-stderr.txt";
  const std::string findings_log = work + "/findings.log";
  fs::create_directories(input_dir);

  auto* shared = static_cast<Shared*>(
      mmap(nullptr, sizeof(Shared), PROT_READ | PROT_WRITE, MAP_SHARED | MAP_ANONYMOUS, -1, 0));
  *shared = Shared{-1, 0, 0, 0, 0};
  const auto t0 = std::chrono::steady_clock::now();
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };

  std::int64_t next = 0;
  while (next < options.max_inputs && shared->stop == 0) {
    std::fflush(nullptr);
    ++summary.restarts;
    const pid_t pid = fork();
    if (pid == 0) {
      redirect(STDIN_FILENO, "/dev/null", O_RDONLY);
      redirect(STDOUT_FILENO, "/dev/null", O_WRONLY);
      redirect(STDERR_FILENO, stderr_path, O_WRONLY | O_CREAT | O_TRUNC);
      limit_child();
      signal(SIGALRM, SIG_DFL);
      FILE* log = std::fopen(findings_log.c_str(), "a");
      for (std::int64_t i = next; i < options.max_inputs; ++i) {
        if (options.max_seconds > 0 && elapsed() > options.max_seconds) {
          shared->stop = 1;
          break;
        }
        const FuzzCase c = make_input(seeds, options.seed, i);
        clear_dir(input_dir);
        write_case(input_dir, c);
        // stderr holds only this input's messages, so that a report is this input's.
        if (ftruncate(STDERR_FILENO, 0) == 0) lseek(STDERR_FILENO, 0, SEEK_SET);
        shared->current = i;
        alarm(static_cast<unsigned>(options.timeout_seconds));
        const ReadVerdict v = read_case_files(input_dir, c.main);
        alarm(0);
        shared->current = -1;
        if (v.outcome == Outcome::kImage) ++shared->images;
        if (v.outcome == Outcome::kStatus) ++shared->statuses;
        if (v.outcome == Outcome::kFinding && log != nullptr) {
          std::string detail = v.detail;
          std::replace(detail.begin(), detail.end(), '\n', ' ');
          std::fprintf(log, "%lld\t%s\n", static_cast<long long>(i), detail.c_str());
          std::fflush(log);
        }
        ++shared->done;
      }
      if (log != nullptr) std::fclose(log);
      std::fflush(nullptr);
      _exit(0);  // no destructors, no leak check of the whole run (see README, "Fuzzing")
    }
    int status = 0;
    if (options.progress) {
      std::int64_t last = 0;
      while (waitpid(pid, &status, WNOHANG) == 0) {
        usleep(200000);
        if (shared->done / 10000 != last / 10000) {
          last = shared->done;
          std::fprintf(stderr, "fuzz: %lld inputs, %.0f s, %lld findings logged\n",
                       static_cast<long long>(shared->done), elapsed(),
                       static_cast<long long>(summary.findings.size()));
        }
      }
    } else {
      waitpid(pid, &status, 0);
    }
    const bool clean = WIFEXITED(status) && WEXITSTATUS(status) == 0 && shared->current < 0;
    if (clean) break;
    // The child died in input `current`: regenerate it, record it, and go on after it.
    const std::int64_t bad = shared->current >= 0 ? shared->current : next;
    Finding f;
    f.index = bad;
    const FuzzCase c = make_input(seeds, options.seed, bad);
    f.family = c.family;
    f.detail = describe_death(status, stderr_path, &f.kind);
    f.saved = save_case(options.findings_dir, c, bad, f.kind, f.detail);
    summary.findings.push_back(f);
    ++shared->done;
    shared->current = -1;
    next = bad + 1;
  }

  // Findings the child survived (exceptions, bad statuses, bad images).
  std::ifstream log(findings_log);
  std::string line;
  while (std::getline(log, line)) {
    const std::size_t tab = line.find('\t');
    if (tab == std::string::npos) continue;
    Finding f;
    f.index = std::atoll(line.substr(0, tab).c_str());
    f.detail = line.substr(tab + 1);
    f.kind = f.detail.substr(0, f.detail.find(':'));
    const FuzzCase c = make_input(seeds, options.seed, f.index);
    f.family = c.family;
    f.saved = save_case(options.findings_dir, c, f.index, f.kind, f.detail);
    summary.findings.push_back(f);
  }
  std::sort(summary.findings.begin(), summary.findings.end(),
            [](const Finding& a, const Finding& b) { return a.index < b.index; });

  summary.inputs = shared->done;
  summary.images = shared->images;
  summary.statuses = shared->statuses;
  summary.seconds = elapsed();
  for (std::int64_t i = 0; i < summary.inputs; ++i) {
    // Cheap: the family is the first draw of input i.
    Rng rng(options.seed * 0x100000001B3ull ^
            static_cast<std::uint64_t>(i) * 0x9E3779B97F4A7C15ull);
    rng.next();
    ++summary.inputs_per_family[seeds[rng.below(seeds.size())].family];
  }
  munmap(shared, sizeof(Shared));
  std::error_code ec;
  if (options.work_dir.empty()) fs::remove_all(work, ec);
  return summary;
}

std::vector<Finding> replay_directory(const std::string& dir, int timeout_seconds,
                                      std::vector<std::string>* files) {
  static const char* kMainExtensions[] = {".nii",  ".gz",  ".hdr", ".nrrd",
                                          ".nhdr", ".mha", ".mhd", ".v"};
  std::vector<std::string> mains;
  std::error_code ec;
  for (const auto& e : fs::recursive_directory_iterator(dir, ec)) {
    if (!e.is_regular_file()) continue;
    const std::string ext = e.path().extension().string();
    if (std::find(std::begin(kMainExtensions), std::end(kMainExtensions), ext) ==
        std::end(kMainExtensions))
      continue;
    mains.push_back(e.path().string());
  }
  std::sort(mains.begin(), mains.end());
  if (files != nullptr) *files = mains;

  std::vector<Finding> findings;
  const std::string stderr_path =
      (fs::temp_directory_path() / ("voxmesh_fuzz_replay_" + std::to_string(::getpid()))).string();
  for (const std::string& path : mains) {
    std::fflush(nullptr);
    const pid_t pid = fork();
    if (pid == 0) {
      redirect(STDERR_FILENO, stderr_path, O_WRONLY | O_CREAT | O_TRUNC);
      limit_child();
      signal(SIGALRM, SIG_DFL);
      alarm(static_cast<unsigned>(timeout_seconds));
      const fs::path p(path);
      const ReadVerdict v = read_case_files(p.parent_path().string(), p.filename().string());
      alarm(0);
      if (v.outcome == Outcome::kFinding) {
        std::fprintf(stderr, "ERROR %s\n", v.detail.c_str());
        std::fflush(stderr);
        _exit(3);
      }
#if defined(VOXMESH_FUZZ_ASAN)
      // One input per child here, so its leaks are its own (LSAN_OPTIONS suppressions apply).
      if (__lsan_do_recoverable_leak_check() != 0) _exit(kSanitizerExit);
#endif
      _exit(0);
    }
    int status = 0;
    waitpid(pid, &status, 0);
    if (WIFEXITED(status) && WEXITSTATUS(status) == 0) continue;
    Finding f;
    f.family = path;
    f.detail = describe_death(status, stderr_path, &f.kind);
    if (WIFEXITED(status) && WEXITSTATUS(status) == 3) f.kind = "result";
    f.saved = path;
    findings.push_back(f);
  }
  fs::remove(stderr_path, ec);
  return findings;
}

}  // namespace voxmesh::fuzz
