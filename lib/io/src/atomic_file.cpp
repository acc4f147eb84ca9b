#include "voxmesh/io/atomic_file.h"

#include <unistd.h>

#include <atomic>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <system_error>
#include <vector>

namespace voxmesh::io {

namespace fs = std::filesystem;

AtomicFile::AtomicFile(std::string path)
    : path_(std::move(path)), temp_path_(path_ + ".tmp" + std::to_string(::getpid())) {}

AtomicFile::AtomicFile(std::string path, TempLayout layout)
    : path_(std::move(path)), layout_(layout) {
  if (layout_ == TempLayout::kSuffix) {
    temp_path_ = path_ + ".tmp" + std::to_string(::getpid());
    return;
  }
  // The counter keeps two writers of one process (threads, or a retry after a failure
  // whose directory is still being removed) apart; the pid keeps processes apart.
  static std::atomic<unsigned> counter{0};
  const fs::path final_path(path_);
  const std::string name = final_path.filename().string();
  const fs::path dir = final_path.parent_path();
  const std::string temp_name =
      "." + name + ".tmp" + std::to_string(::getpid()) + "." + std::to_string(counter.fetch_add(1));
  temp_dir_ = (dir.empty() ? fs::path(temp_name) : dir / temp_name).string();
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
  std::error_code ec;
  if (!fs::create_directory(temp_dir_, ec) || ec) {
    ready_ = Status::error(ErrorCode::kIoError, "cannot create temporary directory " + temp_dir_ +
                                                    ": " + (ec ? ec.message() : "already exists"));
    temp_dir_.clear();  // not ours: never remove it
  }
}

AtomicFile::~AtomicFile() {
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
  if (layout_ == TempLayout::kSuffix) {
    if (std::rename(temp_path_.c_str(), path_.c_str()) != 0) {
      return Status::error(ErrorCode::kIoError, "cannot rename " + temp_path_ + " to " + path_ +
                                                    ": " + std::strerror(errno));
    }
    committed_ = true;
    return Status::ok();
  }
  if (!ready_.is_ok()) return ready_;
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
    const fs::path to = dir.empty() ? from.filename() : dir / from.filename();
    if (std::rename(from.c_str(), to.c_str()) != 0) {
      return Status::error(ErrorCode::kIoError, "cannot rename " + from.string() + " to " +
                                                    to.string() + ": " + std::strerror(errno));
    }
  }
  if (std::rename(temp_path_.c_str(), path_.c_str()) != 0) {
    return Status::error(ErrorCode::kIoError, "cannot rename " + temp_path_ + " to " + path_ +
                                                  ": " + std::strerror(errno));
  }
  fs::remove(temp_dir_, ec);
  temp_dir_.clear();
  committed_ = true;
  return Status::ok();
}

}  // namespace voxmesh::io
