// voxmesh: segmented label images to finite element meshes.
// One executable, one subcommand per file (cmd_*.cpp); this file only dispatches.
#include <tbb/global_control.h>

#include <cstdio>
#include <memory>
#include <vector>

#include "cli_common.h"

int main(int argc, char** argv) {
  using namespace voxmesh::cli;
  CLI::App app{"voxmesh: segmented 3-D label images to conforming finite element meshes"};
  app.require_subcommand(1);
  GlobalOptions global;
  app.add_flag("-q,--quiet", global.quiet, "No progress output");
  app.add_option("--threads", global.threads, "Worker threads (0: all cores)")
      ->check(CLI::Range(0, 1024));
  std::vector<Command> commands = {add_info_command(app, global), add_mesh_command(app, global),
                                   add_phantom_command(app, global), add_check_command(app, global),
                                   add_surface_command(app, global)};
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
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
