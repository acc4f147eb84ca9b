#include "cli_label_selection.h"

#include <cstdio>
#include <map>
#include <sstream>

namespace voxmesh::cli {

namespace {

Status flag_error(const char* flag, const Status& status) {
  return Status::error(status.code(), std::string(flag) + ": " + status.message());
}

Result<Label> parse_label(int v, const char* flag) {
  if (v < 0 || v > kMaxLabel) {
    return Status::error(
        ErrorCode::kInvalidArgument,
        std::string(flag) + ": label " + std::to_string(v) + " is outside 0..65535");
  }
  return static_cast<Label>(v);
}

}  // namespace

void add_label_selection_options(CLI::App* app, LabelSelectionArgs& args, const std::string& what) {
  app->add_option("--labels", args.keep, "Only these labels (comma separated) to " + what)
      ->delimiter(',');
  app->add_option("--drop", args.drop, "Labels (comma separated) not to " + what)->delimiter(',');
  app->add_option("--merge", args.merge,
                  "Merge label FROM into TO before the others (FROM:TO, repeatable, applied in "
                  "order; cycles are refused)")
      ->delimiter(',');
}

Result<image::LabelSelection> parse_label_selection(const LabelSelectionArgs& args) {
  image::LabelSelection sel;
  for (int v : args.keep) {
    auto l = parse_label(v, "--labels");
    if (!l) return l.status();
    sel.keep.push_back(*l);
  }
  for (int v : args.drop) {
    auto l = parse_label(v, "--drop");
    if (!l) return l.status();
    sel.drop.push_back(*l);
  }
  for (const auto& m : args.merge) {
    int from = -1, to = -1;
    char colon = 0, extra = 0;
    std::istringstream is(m);
    if (!(is >> from >> colon >> to) || colon != ':' || (is >> extra)) {
      return Status::error(ErrorCode::kInvalidArgument, "--merge expects FROM:TO, got '" + m + "'");
    }
    auto f = parse_label(from, "--merge");
    if (!f) return f.status();
    auto t = parse_label(to, "--merge");
    if (!t) return t.status();
    sel.merge.emplace_back(*f, *t);
  }
  // Validated piece by piece so that a refusal names the flag it came from.
  image::LabelSelection keep_only;
  keep_only.keep = sel.keep;
  if (auto s = keep_only.validate(); !s) return flag_error("--labels", s);
  image::LabelSelection merge_only;
  merge_only.merge = sel.merge;
  if (auto s = merge_only.validate(); !s) return flag_error("--merge", s);
  if (auto s = sel.validate(); !s) return flag_error("--labels/--drop", s);
  return sel;
}

int warn_about_label_selection(const image::LabelSelection& selection,
                               const image::LabelImage& image) {
  const std::map<Label, std::int64_t> counts = image::label_counts(image);
  int warnings = 0;
  auto absent = [&](const char* flag, Label l) {
    if (counts.count(l)) return;
    std::fprintf(stderr, "voxmesh: warning: %s: label %u is not in the image\n", flag,
                 static_cast<unsigned>(l));
    ++warnings;
  };
  for (Label l : selection.keep) absent("--labels", l);
  for (Label l : selection.drop) absent("--drop", l);
  for (std::size_t i = 0; i < selection.merge.size(); ++i) {
    absent("--merge", selection.merge[i].first);
    for (std::size_t j = 0; j < i; ++j) {
      const auto [from, to] = selection.merge[i];
      if (selection.merge[j].first == to && from != to) {
        std::fprintf(stderr,
                     "voxmesh: warning: --merge: %u:%u comes after %u:%u; merges apply in order, "
                     "so the voxels of %u stop at %u (give %u:%u first to merge them on)\n",
                     from, to, selection.merge[j].first, selection.merge[j].second, from, to,
                     selection.merge[j].first, selection.merge[j].second);
        ++warnings;
        break;
      }
    }
  }
  return warnings;
}

}  // namespace voxmesh::cli
