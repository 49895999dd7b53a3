#pragma once
// Crash-safe appends to an HDF5 file (libhdf5 1.10 has no journal of its
// own): a virtual file driver that, before libhdf5 first overwrites a byte
// the file held when it was opened, saves the old bytes in PATH.undo and
// syncs them. A process killed in the middle of an append leaves the undo
// journal beside the file; the next open, for reading or writing, copies the
// old bytes back and cuts the file to its old length, so the file is again
// exactly what it was before the append (as SQLite's rollback journal does).
//
// PATH.undo, little endian:
//   header  "AMFUNDO1", u64 the file's length at open, u32 CRC-32 of the 16 bytes
//   records u64 offset, u64 length, the old bytes, u32 CRC-32 of all three
// A record is synced before the overwrite it protects, so a torn last
// record protects a write that never happened, and is ignored.
//
// While an append runs its process holds an exclusive flock on PATH.undo: a
// journal that can be locked belongs to a process that has ended.
#include <hdf5.h>

#include <string>

namespace amflow::policy::detail {

/// A file-access property list (the caller closes it) whose driver journals
/// overwrites to `path` + ".undo" when the file is opened for writing.
hid_t undo_fapl();

/// The journal's path for a data file.
std::string undo_journal_path(const std::string& path);

/// Called when an append to `path` has succeeded, just before its file is
/// closed: that close, after syncing the file, removes the journal (the
/// commit) while it still holds the journal's lock. A close without it keeps
/// the journal, and roll_back_interrupted_append undoes the append.
void arm_commit(const std::string& path);

/// Why the driver's last failed call on this thread failed (libhdf5 reports
/// only that it did), and forgets it; empty if none.
std::string take_driver_error();

/// If an undo journal exists beside `path` and no living process holds it,
/// puts the saved bytes back, restores the file's length, syncs and removes
/// the journal. Returns true if it rolled back. @throws std::runtime_error
/// if another process is appending (the journal is locked) or the rollback
/// cannot be written.
bool roll_back_interrupted_append(const std::string& path);

/// Tests only: the driver ends the process with _exit(99) at the
/// `n`-th call of its write (1-based) or journal record, counting both;
/// 0 turns it off. Simulates a kill at every step of an append.
void crash_after_driver_steps(int n);

}  // namespace amflow::policy::detail
