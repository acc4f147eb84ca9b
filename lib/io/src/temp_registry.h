// The temporary files and directories of the AtomicFiles in flight, removed when the
// process is killed by SIGINT, SIGTERM or SIGHUP. Private to the io module.
//
// The signal handler may only call async-signal-safe functions, so the registry is a
// fixed array of path buffers filled before the temporary exists; the handler walks it
// with unlink/rmdir (a directory's entries are listed with the getdents64 system call,
// not opendir, which allocates), then re-raises the signal with its default action so
// the exit status still says "killed by signal".
#pragma once

#include <string>

namespace voxmesh::io::detail {

// Slots available; an AtomicFile beyond this many in flight is not registered (it is
// still removed by its destructor, just not on a signal).
constexpr int kMaxTempsInFlight = 64;

// Registers `path` (a file, or a directory whose entries are removed first) and installs
// the handlers on first use, for each signal whose disposition is still the default (a
// handler or SIG_IGN set by the host program is left alone). Returns the slot, or -1
// when the registry is full or the path does not fit a slot.
int register_temp(const std::string& path, bool directory);
// Forgets a slot (-1 is ignored); call before removing or renaming the temporary.
void unregister_temp(int slot);

// The renames of a commit, guarded against a fatal signal handled on another thread (a
// TBB worker may take a process-directed signal while this thread renames): the handler
// waits for a commit in progress to finish (the output is then complete) and a commit
// does not start once a handler runs (the temporaries are then removed). The calling
// thread blocks SIGINT/SIGTERM/SIGHUP between the two calls, so a signal aimed at it is
// taken when the commit is over. begin_commit() does not return when a handler is
// already running: the process is about to die of its signal.
void begin_commit();
void end_commit();

}  // namespace voxmesh::io::detail
