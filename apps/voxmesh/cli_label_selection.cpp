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

std::vector<std::string> label_selection_warnings(const image::LabelSelection& selection,
                                                  const image::LabelImage& image) {
  const std::map<Label, std::int64_t> counts = image::label_counts(image);
  std::vector<std::string> out;
  auto absent = [&](const char* flag, Label l) {
    if (!counts.count(l)) {
      out.push_back(std::string(flag) + ": label " + std::to_string(l) + " is not in the image");
    }
  };
  for (Label l : selection.keep) absent("--labels", l);
  for (Label l : selection.drop) absent("--drop", l);
  for (std::size_t i = 0; i < selection.merge.size(); ++i) {
    const auto [from, to] = selection.merge[i];
    absent("--merge", from);
    for (std::size_t j = 0; j < i; ++j) {
      const auto [earlier_from, earlier_to] = selection.merge[j];
      if (earlier_from == to && from != to) {
        const std::string pair = std::to_string(from) + ":" + std::to_string(to);
        const std::string earlier = std::to_string(earlier_from) + ":" + std::to_string(earlier_to);
        out.push_back("--merge: " + pair + " comes after " + earlier +
                      "; merges apply in order, so the voxels of " + std::to_string(from) +
                      " stop at " + std::to_string(to) + " (give " + earlier +
                      " last to merge them on)");
        break;
      }
    }
  }
  return out;
}

Status apply_label_selection_with_warnings(const image::LabelSelection& selection,
                                           image::LabelImage& image) {
  const std::vector<std::string> warnings = label_selection_warnings(selection, image);
  Status s = image::apply_label_selection(selection, image);
  if (s.code() == ErrorCode::kEmptyLabels && !warnings.empty()) {
    std::string why;
    for (const std::string& w : warnings) why += (why.empty() ? "" : "; ") + w;
    return Status::error(s.code(), s.message() + " (" + why + ")");
  }
  if (!s.is_ok()) return s;
  for (const std::string& w : warnings) std::fprintf(stderr, "voxmesh: warning: %s\n", w.c_str());
  return Status::ok();
}

}  // namespace voxmesh::cli
