// voxmesh: segmented label images to finite element meshes.
// One executable, one subcommand per file (cmd_*.cpp); this file only dispatches.
#include <tbb/global_control.h>

#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "cli_common.h"
#include "cmd_template.h"
#include "voxmesh/io/versions.h"

namespace {

// The subcommand argv names, or "" when there is none (only options). Global options
// are skipped with their values, so "voxmesh --threads 2 mseh" finds "mseh".
std::string subcommand_word(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    const char* a = argv[i];
    if (std::strcmp(a, "--") == 0) return i + 1 < argc ? argv[i + 1] : "";
    if (std::strcmp(a, "--threads") == 0) {
      ++i;  // its value
      continue;
    }
    if (a[0] == '-') continue;
    return a;
  }
  return "";
}

}  // namespace

int main(int argc, char** argv) {
  using namespace voxmesh::cli;
  CLI::App app{"voxmesh: segmented 3-D label images to conforming finite element meshes"};
  app.require_subcommand(1);
  // Inherited by the subcommands added below: "voxmesh mesh ... --quiet" works like
  // "voxmesh --quiet mesh ...".
  app.fallthrough();
  app.set_version_flag("--version", std::string("voxmesh ") + VOXMESH_VERSION + " (built with " +
                                        voxmesh::io::library_versions() + ")");
  GlobalOptions global;
  app.add_flag("-q,--quiet", global.quiet, "No progress output");
  app.add_option("--threads", global.threads, "Worker threads (0: all cores)")
      ->check(CLI::Range(0, 1024));
  std::vector<Command> commands = {
      add_info_command(app, global),     add_mesh_command(app, global),
      add_phantom_command(app, global),  add_check_command(app, global),
      add_quality_command(app, global),  add_surface_command(app, global),
      add_template_command(app, global), add_improve_command(app, global),
      add_fit_command(app, global),      add_validate_command(app, global)};
  app.footer("Run 'voxmesh SUBCOMMAND --help' for a subcommand's options and an example.\n\n" +
             exit_codes_help());

  // CLI11 would call a misspelt subcommand an unexpected positional argument.
  if (const std::string word = subcommand_word(argc, argv); !word.empty()) {
    std::string known;
    bool found = false;
    for (const auto& c : commands) {
      found |= c.app->get_name() == word;
      known += (known.empty() ? "" : ", ") + c.app->get_name();
    }
    if (!found) {
      std::fprintf(stderr, "voxmesh: error: unknown subcommand '%s' (known: %s)\n", word.c_str(),
                   known.c_str());
      return kExitUsage;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "voxmesh: error: %s\n", e.what());
    std::fprintf(stderr, "Run with --help for more information.\n");
    return kExitUsage;
  }
  std::unique_ptr<tbb::global_control> threads;
  if (global.threads > 0) {
    threads = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                    static_cast<std::size_t>(global.threads));
  }
  for (const auto& c : commands) {
    if (c.app->parsed()) {
      try {
        return c.run();
      } catch (const std::bad_alloc&) {
        std::fprintf(stderr, "voxmesh: error: out of memory\n");
        return kExitFailure;
      } catch (const std::exception& e) {
        std::fprintf(stderr, "voxmesh: error: %s\n", e.what());
        return kExitFailure;
      }
    }
  }
  return kExitUsage;
}
