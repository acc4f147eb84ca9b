#include "voxmesh/io/atomic_file.h"

#include <limits.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cctype>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <system_error>
#include <vector>

#include "temp_registry.h"
#include "voxmesh/io/output_paths.h"

namespace voxmesh::io {

namespace fs = std::filesystem;

namespace {

// FNV-1a, 64 bit: a short, stable tag for a name that had to be cut.
std::string hash_hex(const std::string& s) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ull;
  }
  char out[17];
  std::snprintf(out, sizeof out, "%016llx", static_cast<unsigned long long>(h));
  return out;
}

// ".<name>.tmp<pid>.<n>" in at most `limit` bytes: when it does not fit, <name> is cut
// and followed by a hash of the whole name, so two long names sharing a prefix still get
// different temporaries. Empty when not even the hash and the counter fit.
std::string temp_name(const std::string& name, std::size_t limit) {
  static std::atomic<unsigned> counter{0};
  const std::string tag =
      ".tmp" + std::to_string(::getpid()) + "." + std::to_string(counter.fetch_add(1));
  std::string full = "." + name + tag;
  if (full.size() <= limit) return full;
  const std::string hash = "~" + hash_hex(name);
  const std::size_t fixed = 1 + hash.size() + tag.size();
  if (limit < fixed) return {};
  return "." + name.substr(0, limit - fixed) + hash + tag;
}

std::string join(const fs::path& dir, const std::string& name) {
  return (dir.empty() ? fs::path(name) : dir / name).string();
}

// Gives `temp` the mode of the existing `target` and, when the process may, its owner
// and group (chown fails with EPERM for other users: then the group alone is tried, and
// failing that the file keeps ours, which is what any editor does).
void adopt_metadata(const std::string& temp, const std::string& target) {
  struct stat old;
  if (::stat(target.c_str(), &old) != 0) return;  // a new file: umask decides
  ::chmod(temp.c_str(), old.st_mode & 07777);
  struct stat now;
  if (::stat(temp.c_str(), &now) != 0) return;
  if (now.st_uid == old.st_uid && now.st_gid == old.st_gid) return;
  if (::chown(temp.c_str(), old.st_uid, old.st_gid) != 0) {
    if (::chown(temp.c_str(), static_cast<uid_t>(-1), old.st_gid) != 0) return;
  }
  // chown clears set-user/group-id bits: set the mode again.
  ::chmod(temp.c_str(), old.st_mode & 07777);
}

Status rename_over(const std::string& from, const std::string& to) {
  VOXMESH_RETURN_IF_ERROR(check_replaceable(to));
  adopt_metadata(from, to);
  if (std::rename(from.c_str(), to.c_str()) != 0) {
    return Status::error(ErrorCode::kIoError,
                         "cannot rename " + from + " to " + to + ": " + std::strerror(errno));
  }
  return Status::ok();
}

void stop_for_test_hook() {
  if (std::getenv("VOXMESH_TEST_STOP_BEFORE_COMMIT") == nullptr) return;
  ::raise(SIGSTOP);
  // A signal sent while stopped may be taken by another thread (a TBB worker) when the
  // process continues; give its handler the time to start, so that the test sees the
  // commit refused (nothing left) rather than, by chance, finished (the whole output).
  ::usleep(200 * 1000);
}

// begin_commit/end_commit around the renames, however commit() returns.
class CommitGuard {
 public:
  CommitGuard() { detail::begin_commit(); }
  ~CommitGuard() { detail::end_commit(); }
  CommitGuard(const CommitGuard&) = delete;
  CommitGuard& operator=(const CommitGuard&) = delete;
};

}  // namespace

AtomicFile::AtomicFile(std::string path) : AtomicFile(std::move(path), TempLayout::kSuffix) {}

AtomicFile::AtomicFile(std::string path, TempLayout layout)
    : path_(resolve_output_path(path)), layout_(layout) {
  ready_ = check_replaceable(path_);
  if (layout_ == TempLayout::kSuffix) {
    prepare_suffix();
  } else {
    prepare_directory();
  }
}

namespace {

// The longest temporary name that keeps a path of `used` other bytes below PATH_MAX and
// the name itself within NAME_MAX.
std::size_t temp_name_limit(std::size_t used) {
  if (used >= PATH_MAX - 1) return 0;
  return std::min<std::size_t>(NAME_MAX, PATH_MAX - 1 - used);
}

Status path_too_long(const std::string& path) {
  return Status::error(ErrorCode::kIoError,
                       "cannot write " + path + ": the path leaves no room below PATH_MAX (" +
                           std::to_string(PATH_MAX) + " bytes) for a temporary name beside it");
}

}  // namespace

void AtomicFile::prepare_suffix() {
  const fs::path final_path(path_);
  const fs::path dir = final_path.parent_path();
  const std::string temp =
      temp_name(final_path.filename().string(), temp_name_limit(dir.string().size() + 1));
  if (temp.empty()) {
    if (ready_.is_ok()) ready_ = path_too_long(path_);
    temp_path_.clear();  // nothing to write to: ready() says why
    return;
  }
  temp_path_ = join(dir, temp);
  registry_slot_ = detail::register_temp(temp_path_, /*directory=*/false);
}

void AtomicFile::prepare_directory() {
  const fs::path final_path(path_);
  const std::string name = final_path.filename().string();
  const fs::path dir = final_path.parent_path();
  // "<dir>/<temp dir>/<name>": the file inside keeps the final name, so only the
  // directory's name can give way.
  const std::string temp = temp_name(name, temp_name_limit(dir.string().size() + 2 + name.size()));
  if (temp.empty()) {
    if (ready_.is_ok()) ready_ = path_too_long(path_);
    temp_path_.clear();  // nothing to write to: ready() says why
    return;
  }
  temp_dir_ = join(dir, temp);
  // The extension in lower case: ITK picks its writer by a case-sensitive extension test,
  // and "x.NII.GZ" should be written as NIfTI like "x.nii.gz". commit() restores the name.
  std::string temp_file = name;
  const std::size_t dot = temp_file.find('.', 1);
  if (dot != std::string::npos) {
    for (std::size_t i = dot; i < temp_file.size(); ++i) {
      temp_file[i] = static_cast<char>(std::tolower(static_cast<unsigned char>(temp_file[i])));
    }
  }
  temp_path_ = (fs::path(temp_dir_) / temp_file).string();
  if (!ready_.is_ok()) {
    temp_dir_.clear();  // never created
    return;
  }
  // Registered before it exists, so that no moment has an unregistered temporary.
  registry_slot_ = detail::register_temp(temp_dir_, /*directory=*/true);
  std::error_code ec;
  if (!fs::create_directory(temp_dir_, ec) || ec) {
    ready_ = Status::error(ErrorCode::kIoError, "cannot create temporary directory " + temp_dir_ +
                                                    ": " + (ec ? ec.message() : "already exists"));
    detail::unregister_temp(registry_slot_);
    registry_slot_ = -1;
    temp_dir_.clear();  // not ours: never remove it
  }
}

AtomicFile::~AtomicFile() {
  detail::unregister_temp(registry_slot_);
  if (layout_ == TempLayout::kSuffix) {
    if (!committed_) std::remove(temp_path_.c_str());
    return;
  }
  // After a commit the directory is already gone; after a failure it may hold partial
  // files (a header without its data) that must not survive.
  if (!temp_dir_.empty()) {
    std::error_code ec;
    fs::remove_all(temp_dir_, ec);
  }
}

Status AtomicFile::commit() {
  if (!ready_.is_ok()) return ready_;
  stop_for_test_hook();
  CommitGuard guard;
  if (layout_ == TempLayout::kSuffix) {
    VOXMESH_RETURN_IF_ERROR(rename_over(temp_path_, path_));
    detail::unregister_temp(registry_slot_);
    registry_slot_ = -1;
    committed_ = true;
    return Status::ok();
  }
  std::error_code ec;
  if (!fs::exists(temp_path_, ec)) {
    return Status::error(ErrorCode::kIoError, "nothing was written to " + temp_path_);
  }
  // Companions (data files of a detached header) go first, so that whoever sees the
  // final header also finds complete data beside it.
  std::vector<fs::path> companions;
  for (const auto& entry : fs::directory_iterator(temp_dir_, ec)) {
    if (entry.path().filename() != fs::path(temp_path_).filename())
      companions.push_back(entry.path());
  }
  if (ec) {
    return Status::error(ErrorCode::kIoError, "cannot list " + temp_dir_ + ": " + ec.message());
  }
  const fs::path dir = fs::path(path_).parent_path();
  for (const fs::path& from : companions) {
    VOXMESH_RETURN_IF_ERROR(rename_over(from.string(), join(dir, from.filename().string())));
  }
  VOXMESH_RETURN_IF_ERROR(rename_over(temp_path_, path_));
  detail::unregister_temp(registry_slot_);
  registry_slot_ = -1;
  fs::remove(temp_dir_, ec);
  temp_dir_.clear();
  committed_ = true;
  return Status::ok();
}

}  // namespace voxmesh::io
