#include "vista_session.h"

#include <sys/stat.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cerrno>
#include <climits>
#include <csetjmp>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "image_checks.h"
#include "vista_attributes.h"
#include "voxmesh/io/atomic_file.h"

namespace voxmesh::io::vista {

namespace {

// --- libvistaio handlers --------------------------------------------------------------
// Everything here is reached only with g_mutex held (by a Session).
std::mutex g_mutex;
std::jmp_buf* g_jump = nullptr;
// Plain storage: the handlers run inside libvistaio and must not allocate or throw.
char g_messages[2048];
std::size_t g_messages_length = 0;

void append_message(const char* msg) {
  if (msg == nullptr) return;
  // libvistaio formats "[program: ]Warning: text.\n"; keep "text".
  const char* text = msg;
  for (const char* tag : {"Warning: ", "Fatal: ", "Message: "}) {
    if (const char* p = std::strstr(msg, tag)) {
      text = p + std::strlen(tag);
      break;
    }
  }
  std::size_t n = std::strlen(text);
  while (n > 0 && (text[n - 1] == '\n' || text[n - 1] == '.')) --n;
  if (n == 0) return;
  const std::size_t room = sizeof(g_messages) - 1 - g_messages_length;
  if (g_messages_length > 0 && room > 2) {
    std::memcpy(g_messages + g_messages_length, "; ", 2);
    g_messages_length += 2;
  }
  const std::size_t copy = std::min(n, sizeof(g_messages) - 1 - g_messages_length);
  // The text quotes bytes of the file (an attribute name, say): a control character in
  // it must not break the one-line error message.
  for (std::size_t i = 0; i < copy; ++i) {
    const unsigned char ch = static_cast<unsigned char>(text[i]);
    g_messages[g_messages_length + i] = ch < 0x20 || ch == 0x7f ? '?' : text[i];
  }
  g_messages_length += copy;
  g_messages[g_messages_length] = '\0';
}

extern "C" {
static void on_vista_warning(VistaIOStringConst msg) { append_message(msg); }
// libvistaio calls exit() when a fatal handler returns; jumping back to Session::call is
// the only way to keep the process alive.
static void on_vista_fatal(VistaIOStringConst msg) {
  append_message(msg);
  if (g_jump != nullptr) std::longjmp(*g_jump, 1);
}
}

// --- validating read filter ----------------------------------------------------------

// What read_file knows while libvistaio reads; reached from the filter through g_read.
struct ReadContext {
  std::string path;
  FILE* file = nullptr;   // libvistaio's stream
  FILE* check = nullptr;  // our own stream over the same file, for validation
  std::int64_t file_size = 0;
  std::int64_t offset = 0;  // libvistaio's current offset into the binary part, mirrored
  Status error;
  VistaIOAttrList result = nullptr;
};
ReadContext* g_read = nullptr;

bool parse_int64(const char* s, std::int64_t* out) {
  if (s == nullptr || *s == '\0') return false;
  errno = 0;
  char* end = nullptr;
  long long v = std::strtoll(s, &end, 10);
  if (errno != 0 || end == s || *end != '\0') return false;
  *out = v;
  return true;
}

// Packed size in bits of a Vista numeric repn named `name`, 0 when unknown.
int repn_bits(const char* name, VistaIORepnKind* kind) {
  struct Entry {
    const char* name;
    VistaIORepnKind kind;
    int bits;
  };
  static const Entry kTable[] = {{"bit", VistaIOBitRepn, 1},       {"ubyte", VistaIOUByteRepn, 8},
                                 {"sbyte", VistaIOSByteRepn, 8},   {"short", VistaIOShortRepn, 16},
                                 {"long", VistaIOLongRepn, 32},    {"float", VistaIOFloatRepn, 32},
                                 {"double", VistaIODoubleRepn, 64}};
  if (name == nullptr) return 0;
  for (const Entry& e : kTable) {
    if (std::strcmp(name, e.name) == 0) {
      if (kind != nullptr) *kind = e.kind;
      return e.bits;
    }
  }
  return 0;
}

std::uint32_t read_be32(const unsigned char* p) {
  return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) |
         std::uint32_t{p[3]};
}

Status corrupt(const ReadContext& c, const std::string& what) {
  return Status::error(ErrorCode::kCorruptFile, c.path + ": " + what);
}

// An integer attribute of an object; `fallback` when absent and optional.
Status int_attr(const ReadContext& c, VistaIOBundle b, const char* name, bool required,
                std::int64_t fallback, std::int64_t* out) {
  const char* s = get_string_attr(b->list, name);
  if (s == nullptr) {
    if (required)
      return corrupt(c, std::string(b->type_name) + " lacks its \"" + name + "\" attribute");
    *out = fallback;
    return Status::ok();
  }
  if (!parse_int64(s, out)) {
    return corrupt(
        c, std::string(b->type_name) + " attribute " + name + " is \"" + s + "\", not an integer");
  }
  return Status::ok();
}

Status check_image_object(const ReadContext& c, VistaIOBundle b, std::int64_t length) {
  std::int64_t nbands = 0, nrows = 0, ncolumns = 0;
  VOXMESH_RETURN_IF_ERROR(int_attr(c, b, "nbands", false, 1, &nbands));
  VOXMESH_RETURN_IF_ERROR(int_attr(c, b, "nrows", true, 0, &nrows));
  VOXMESH_RETURN_IF_ERROR(int_attr(c, b, "ncolumns", true, 0, &ncolumns));
  const char* repn = get_string_attr(b->list, "repn");
  const int bits = repn_bits(repn, nullptr);
  if (bits == 0) {
    return Status::error(ErrorCode::kUnsupportedFormat, c.path + ": image pixel repn \"" +
                                                            (repn ? repn : "(missing)") +
                                                            "\" is not a numeric type");
  }
  if (nbands <= 0 || nrows <= 0 || ncolumns <= 0 || nbands > INT_MAX || nrows > INT_MAX ||
      ncolumns > INT_MAX) {
    return corrupt(c, "image size " + std::to_string(ncolumns) + " x " + std::to_string(nrows) +
                          " x " + std::to_string(nbands) + " is invalid");
  }
  const std::array<std::int64_t, 3> size{ncolumns, nrows, nbands};
  std::int64_t npixels = 0;
  const bool countable = !__builtin_mul_overflow(ncolumns, nrows, &npixels) &&
                         !__builtin_mul_overflow(npixels, nbands, &npixels) &&
                         npixels <= detail::kMaxVoxels;
  const std::int64_t expected = !countable  ? 0
                                : bits == 1 ? (npixels + 7) / 8
                                            : npixels * (bits / 8);
  // The data block was checked against the file size by the caller: a size the block does
  // not match is a damaged header ("truncated" when it claims more), before any memory
  // check would call it too large. (Beyond the voxel limit it is too large either way.)
  if (countable && expected > length) {
    return corrupt(c, "truncated: the image of " + std::to_string(ncolumns) + " x " +
                          std::to_string(nrows) + " x " + std::to_string(nbands) + " " + repn +
                          " needs " + std::to_string(expected) +
                          " bytes of data but its block holds " + std::to_string(length));
  }
  // libvistaio holds the packed block and the decoded image, we the labels.
  VOXMESH_RETURN_IF_ERROR(detail::check_image_size(size, 2 * ((bits + 7) / 8), c.path));
  // libvistaio 1.2 counts pixels and bytes in int.
  if (expected > INT_MAX) {
    return Status::error(ErrorCode::kTooLarge,
                         c.path +
                             ": Vista images are limited to 2 GiB of pixel data, this one "
                             "declares " +
                             std::to_string(expected) + " bytes");
  }
  if (expected != length) {
    return corrupt(c, "image of " + std::to_string(ncolumns) + " x " + std::to_string(nrows) +
                          " x " + std::to_string(nbands) + " " + repn + " needs " +
                          std::to_string(expected) + " bytes of data but declares " +
                          std::to_string(length));
  }
  return Status::ok();
}

// Walks the node records of a graph's data block (index, nadj, adjacencies, optional
// weights, nfields values), so that libvistaio's decoder, which indexes its node table
// with the stored index unchecked, only ever sees consistent data.
Status check_graph_object(const ReadContext& c, VistaIOBundle b, std::int64_t start,
                          std::int64_t length) {
  std::int64_t size = 0, nfields = 0, use_weights = 0;
  if (get_string_attr(b->list, "size") != nullptr) {
    VOXMESH_RETURN_IF_ERROR(int_attr(c, b, "size", true, 0, &size));
  } else {
    VOXMESH_RETURN_IF_ERROR(int_attr(c, b, "nnodes", true, 0, &size));  // older files
  }
  VOXMESH_RETURN_IF_ERROR(int_attr(c, b, "nfields", true, 0, &nfields));
  VOXMESH_RETURN_IF_ERROR(int_attr(c, b, "useWeights", false, 0, &use_weights));
  const char* repn = get_string_attr(b->list, "repn");
  const int bits = repn_bits(repn, nullptr);
  if (bits < 8) {
    return Status::error(
        ErrorCode::kUnsupportedFormat,
        c.path + ": graph node repn \"" + (repn ? repn : "(missing)") + "\" is not supported");
  }
  if (size <= 0 || size > INT_MAX || nfields <= 0 || nfields > 1024) {
    return corrupt(c, "graph with size " + std::to_string(size) + " and nfields " +
                          std::to_string(nfields) + " is invalid");
  }
  const std::int64_t value_bytes = nfields * (bits / 8);
  const std::int64_t weight_bytes = use_weights ? 4 : 0;
  const std::int64_t adjacency_bytes = 4 + weight_bytes;
  // Each node needs at least index + nadj + weight + values: refuse an absurd size
  // before walking (and before libvistaio allocates its node table).
  const std::int64_t min_record = 8 + weight_bytes + value_bytes;
  if (size > length / min_record) {
    return corrupt(c, "graph declares " + std::to_string(size) + " nodes but its data block of " +
                          std::to_string(length) + " bytes holds at most " +
                          std::to_string(length / min_record));
  }
  if (fseeko(c.check, static_cast<off_t>(start), SEEK_SET) != 0) {
    return corrupt(c, "cannot seek to the graph data");
  }
  std::vector<unsigned char> scratch(
      static_cast<std::size_t>(std::max<std::int64_t>(value_bytes, 4096)));
  std::int64_t consumed = 0;
  std::int64_t expect = 1;
  auto skip = [&](std::int64_t bytes) {
    while (bytes > 0) {
      const std::size_t n = static_cast<std::size_t>(std::min<std::int64_t>(bytes, scratch.size()));
      if (std::fread(scratch.data(), 1, n, c.check) != n) return false;
      bytes -= static_cast<std::int64_t>(n);
    }
    return true;
  };
  while (consumed < length) {
    unsigned char head[8];
    if (length - consumed < 8 || std::fread(head, 1, 8, c.check) != 8) {
      return corrupt(c, "graph data ends inside the record of node " + std::to_string(expect));
    }
    const std::int64_t index = static_cast<std::int32_t>(read_be32(head));
    const std::int64_t nadj = static_cast<std::int32_t>(read_be32(head + 4));
    if (index != expect || index > size) {
      return corrupt(c, "graph node " + std::to_string(expect) + " is stored with index " +
                            std::to_string(index) + " (indices must run 1.." +
                            std::to_string(size) + " in order)");
    }
    consumed += 8;
    const std::int64_t rest = length - consumed;
    if (nadj < 0 || nadj > rest / adjacency_bytes ||
        nadj * adjacency_bytes + weight_bytes + value_bytes > rest) {
      return corrupt(c, "graph node " + std::to_string(index) + " has an invalid record (" +
                            std::to_string(nadj) + " links)");
    }
    const std::int64_t record = nadj * adjacency_bytes + weight_bytes + value_bytes;
    if (!skip(record))
      return corrupt(c, "graph data is truncated at node " + std::to_string(index));
    consumed += record;
    ++expect;
  }
  if (expect - 1 != size) {
    return corrupt(c, "graph declares " + std::to_string(size) + " nodes but holds " +
                          std::to_string(expect - 1));
  }
  return Status::ok();
}

Status check_object(ReadContext& c, VistaIOBundle b, VistaIORepnKind repn) {
  const char* data_text = get_string_attr(b->list, "data");
  const char* length_text = get_string_attr(b->list, "length");
  if (data_text == nullptr && length_text == nullptr) {
    // An object without binary data: only an empty one is acceptable to us.
    if (repn == VistaIOImageRepn) return corrupt(c, "image has no data block");
    return Status::ok();
  }
  std::int64_t data = 0, length = 0;
  if (!parse_int64(data_text, &data) || !parse_int64(length_text, &length) || data < 0 ||
      length < 0) {
    return corrupt(c, std::string(b->type_name) + " has an invalid data/length attribute pair");
  }
  if (data < c.offset) {
    return corrupt(c, std::string(b->type_name) + " data block at offset " + std::to_string(data) +
                          " overlaps the previous block");
  }
  const off_t position = ftello(c.file);  // = start of binary part + c.offset
  if (position < 0) return corrupt(c, "cannot tell the read position");
  // Compared without forming start + length: both come from the file and may be near
  // INT64_MAX (found by the fuzzer: signed overflow).
  const auto truncated = [&](const std::string& need) {
    return corrupt(c, "truncated: the " + std::string(b->type_name) + " data block needs " + need +
                          " but the file has only " + std::to_string(c.file_size) + " bytes");
  };
  if (data - c.offset > c.file_size) {
    return truncated("to start at offset " + std::to_string(data) + " of the binary part");
  }
  const std::int64_t start = static_cast<std::int64_t>(position) + (data - c.offset);
  if (length > c.file_size - start) {
    return truncated(std::to_string(length) + " bytes from byte " + std::to_string(start));
  }
  if (repn == VistaIOImageRepn) VOXMESH_RETURN_IF_ERROR(check_image_object(c, b, length));
  if (repn == VistaIOGraphRepn) VOXMESH_RETURN_IF_ERROR(check_graph_object(c, b, start, length));
  c.offset = data + length;
  return Status::ok();
}

extern "C" {
// Called by VistaIOReadFile for every object before its data is read (see
// VistaIOReadFile(3)); returning FALSE makes libvistaio skip the object's data and keep it
// as an undecoded bundle, which read_file then reports through c.error.
static VistaIOBoolean validate_object(VistaIOBundle bundle, VistaIORepnKind repn) {
  ReadContext* c = g_read;
  if (c == nullptr || !c->error.is_ok()) return FALSE;
  try {
    c->error = check_object(*c, bundle, repn);
  } catch (const std::bad_alloc&) {
    c->error = Status::error(ErrorCode::kTooLarge, c->path + ": out of memory while checking");
  } catch (const std::exception& e) {
    c->error = Status::error(ErrorCode::kInternal, c->path + ": " + e.what());
  }
  return c->error.is_ok() ? TRUE : FALSE;
}
}

// The type names libvistaio can look up. VistaIOLookupType compares the name with each
// entry of its type table and dereferences a NULL name for one it does not know (found
// by the fuzzer: an object "image: )mage {" crashes), so read_file refuses unknown type
// names before libvistaio sees them. Walked in table order, as the lookup does.
bool is_known_type(const std::string& name) {
  for (int k = VistaIOUnknownRepn + 1; k < VistaIONRepnKinds; ++k) {
    const char* known = VistaIORepnName(static_cast<VistaIORepnKind>(k));
    if (known == nullptr) return false;
    if (name == known) return true;
  }
  return false;
}

// The text part of a Vista file is parsed here the way libvistaio's ReadAttrList
// (FileIO.c) parses it, with the same fscanf/fgetc steps, so that every object whose
// type name libvistaio will look up is seen first and an unknown one refused:
//   name  = fscanf " %255[^}: \t\n]", then " %1s" must give ':';
//   value = after ':' (spaces only skipped) '{' starts a nested list; '}' or '\n' is an
//           empty string; else a word (up to whitespace, taking '{', '"', ':' and '}'
//           with it) or a "quoted string" (\-escapes); then, past spaces and tabs, a
//           '{' makes that word or string the object's type name.
// An earlier token scanner guessed at this grammar and missed type names that end in
// ':' ("image: imag: {", found by the fuzzer) and the empty name of "image:\t{". Where
// libvistaio would fail with a message, the scan stops and leaves that to libvistaio.
// Nesting is bounded: libvistaio recurses once per nested list.
constexpr int kMaxVistaNesting = 64;

class VistaTextScan {
 public:
  VistaTextScan(const std::string& path, FILE* f) : path_(path), f_(f) {}

  Status run() {
    std::rewind(f_);
    int version = 0;
    if (std::fscanf(f_, "V-data %d", &version) != 1) return Status::ok();
    return list(0);
  }

 private:
  // One attribute list, from its '{' to its '}' (ReadAttrList).
  Status list(int depth) {
    if (depth > kMaxVistaNesting) {
      return Status::error(ErrorCode::kUnsupportedFormat,
                           path_ + ": Vista attribute lists nested deeper than " +
                               std::to_string(kMaxVistaNesting) + " levels");
    }
    char buf[2] = {};
    if (std::fscanf(f_, " %1s", buf) != 1 || buf[0] != '{') return stop();
    char name[256] = {};
    while (std::fscanf(f_, " %255[^}: \t\n]", name) == 1) {
      if (std::fscanf(f_, " %1s", buf) != 1 || buf[0] != ':') return stop();
      int first = 0;
      do {
        first = std::fgetc(f_);
      } while (first == ' ');
      if (first == '{') {
        std::ungetc(first, f_);
        if (Status s = list(depth + 1); !s || done_) return s;
        continue;
      }
      if (first == '}' || first == '\n') {
        std::ungetc(first, f_);
        continue;
      }
      std::string word;
      if (!read_string(first, &word)) return stop();
      int ch = 0;
      while ((ch = std::fgetc(f_)) == ' ' || ch == '\t') {
      }
      // libvistaio's skip loop also ends at a NUL byte; it does not matter here.
      std::ungetc(ch, f_);
      if (ch == '{') {
        if (!is_known_type(word)) {
          return Status::error(ErrorCode::kCorruptFile, path_ + ": object \"" + shown(name) +
                                                            "\" of unknown Vista type \"" +
                                                            shown(word) + "\"");
        }
        if (Status s = list(depth + 1); !s || done_) return s;
      }
    }
    if (std::fscanf(f_, " %1s", buf) != 1 || buf[0] != '}') return stop();
    return Status::ok();
  }

  // ReadString. A 0xff byte is taken as an ordinary character (the fuzzer found the
  // installed libvistaio reading one inside a type name, "i\x13\xff\xbfe"); where
  // libvistaio stopped at it instead, it would fail, so nothing is refused wrongly.
  bool read_string(int first, std::string* out) {
    const bool quoted = first == '"';
    if (!quoted && first != EOF) std::ungetc(first, f_);
    for (;;) {
      int ch = std::fgetc(f_);
      if (ch == EOF) return false;
      if (quoted) {
        if (ch == '"') return true;
        if (ch == '\\') {
          ch = std::fgetc(f_);
          if (ch == EOF) return false;
          if (ch == '\n') continue;
          if (ch == 'n') ch = '\n';
        }
      } else if (std::isspace(ch)) {
        return true;
      }
      out->push_back(static_cast<char>(ch));
    }
  }

  static std::string shown(const std::string& text) {
    std::string out;
    for (char c : text.substr(0, 40)) {
      const auto u = static_cast<unsigned char>(c);
      out += u < 0x20 || u >= 0x7f ? '?' : c;  // (no bytes of broken UTF-8 either)
    }
    return out;
  }

  // libvistaio fails here with its own message; nothing more to check.
  Status stop() {
    done_ = true;
    return Status::ok();
  }

  const std::string& path_;
  FILE* f_;
  bool done_ = false;
};

Status check_object_types(const std::string& path, FILE* f) { return VistaTextScan(path, f).run(); }

}  // namespace

// --- Session ------------------------------------------------------------------------

Session::Session() : lock_(g_mutex) {
  g_messages_length = 0;
  g_messages[0] = '\0';
  VERBOSE = 1;  // libvistaio drops warnings (our failure reasons) below level 1
  VistaIOSetErrorHandler(&on_vista_fatal);
  VistaIOSetWarningHandler(&on_vista_warning);
}

Session::~Session() {
  VistaIOSetErrorHandler(nullptr);
  VistaIOSetWarningHandler(nullptr);
  g_jump = nullptr;
}

bool Session::call(void (*body)(void*), void* context) {
  std::jmp_buf jump;
  std::jmp_buf* const previous = g_jump;
  g_jump = &jump;
  if (setjmp(jump) != 0) {
    g_jump = previous;
    return false;
  }
  body(context);
  g_jump = previous;
  return true;
}

std::string Session::take_messages() {
  std::string out(g_messages, g_messages_length);
  g_messages_length = 0;
  g_messages[0] = '\0';
  return out;
}

Result<AttrListPtr> Session::read_file(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    return Status::error(ErrorCode::kFileNotFound,
                         "cannot open " + path + ": " + std::strerror(errno));
  }
  ReadContext c;
  c.path = path;
  c.file_size = static_cast<std::int64_t>(st.st_size);
  c.file = std::fopen(path.c_str(), "rb");
  c.check = std::fopen(path.c_str(), "rb");
  if (c.file == nullptr || c.check == nullptr) {
    const std::string reason = std::strerror(errno);
    if (c.file) std::fclose(c.file);
    if (c.check) std::fclose(c.check);
    return Status::error(ErrorCode::kFileNotFound, "cannot open " + path + ": " + reason);
  }
  {
    // Cheap and precise: libvistaio's own message for a non-Vista file is generic.
    char magic[7] = {};
    if (std::fread(magic, 1, 6, c.check) != 6 || std::strncmp(magic, "V-data", 6) != 0) {
      std::fclose(c.file);
      std::fclose(c.check);
      return Status::error(ErrorCode::kCorruptFile,
                           path + " is not a Vista file (it does not start with \"V-data\")");
    }
  }
  if (Status types = check_object_types(path, c.check); !types) {
    std::fclose(c.file);
    std::fclose(c.check);
    return types;
  }
  take_messages();
  g_read = &c;
  const bool finished = call(
      [](void* p) {
        auto* ctx = static_cast<ReadContext*>(p);
        ctx->result = VistaIOReadFile(ctx->file, &validate_object);
      },
      &c);
  g_read = nullptr;
  std::fclose(c.file);
  std::fclose(c.check);
  AttrListPtr list(finished ? c.result : nullptr);
  std::string messages = take_messages();
  if (!c.error.is_ok()) return c.error;
  if (!finished) {
    return Status::error(ErrorCode::kCorruptFile, "libvistaio failed on " + path + ": " + messages);
  }
  if (!list) {
    return Status::error(ErrorCode::kCorruptFile,
                         "cannot read " + path + ": " +
                             (messages.empty() ? std::string("invalid Vista file") : messages));
  }
  return list;
}

Status Session::write_file(VistaIOAttrList list, const std::string& path) {
  AtomicFile file(path);
  VOXMESH_RETURN_IF_ERROR(file.ready());
  FILE* f = std::fopen(file.temp_path().c_str(), "wb");
  if (f == nullptr) {
    return Status::error(ErrorCode::kIoError,
                         "cannot create " + file.temp_path() + ": " + std::strerror(errno));
  }
  // A large stdio buffer: libvistaio writes the header with many small calls.
  std::setvbuf(f, nullptr, _IOFBF, 1 << 20);
  struct Ctx {
    FILE* f;
    VistaIOAttrList list;
    VistaIOBoolean ok;
  } ctx{f, list, FALSE};
  take_messages();
  const bool finished = call(
      [](void* p) {
        auto* x = static_cast<Ctx*>(p);
        x->ok = VistaIOWriteFile(x->f, x->list);
      },
      &ctx);
  const bool flushed = std::fflush(f) == 0;
  const int flush_errno = errno;
  const bool closed = std::fclose(f) == 0;
  const std::string messages = take_messages();
  if (!finished || !ctx.ok) {
    return Status::error(
        ErrorCode::kIoError,
        "cannot write " + path + ": " + (messages.empty() ? "libvistaio failed" : messages));
  }
  if (!flushed || !closed) {
    return Status::error(ErrorCode::kIoError, "cannot write " + path + ": " +
                                                  std::strerror(flushed ? errno : flush_errno));
  }
  return file.commit();
}

}  // namespace voxmesh::io::vista
