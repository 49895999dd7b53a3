#include "hdf5_undo.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <map>
#include <mutex>
#include <stdexcept>
#include <vector>

#if H5_VERS_MAJOR != 1 || H5_VERS_MINOR != 10
#error "hdf5_undo.cpp implements libhdf5 1.10's virtual file driver interface (H5FD_class_t)"
#endif

namespace amflow::policy::detail {
namespace {

constexpr char kMagic[8] = {'A', 'M', 'F', 'U', 'N', 'D', 'O', '1'};
constexpr std::size_t kHeaderBytes = 8 + 8 + 4;

std::atomic<int> g_crash_after{0};
std::atomic<int> g_steps{0};

void step() {
  const int n = g_crash_after.load();
  if (n > 0 && ++g_steps >= n) _exit(99);
}

// The driver's callbacks return only a status to libhdf5, which reports a
// generic failure: the reason is kept here for the caller's message.
thread_local std::string g_error;
// The path whose append succeeded: its close commits (removes the journal
// while still holding its lock).
thread_local std::string g_commit;

std::string errno_text(const std::string& what) { return what + ": " + std::strerror(errno); }

bool write_all(int fd, const void* data, std::size_t n) {
  const auto* p = static_cast<const unsigned char*>(data);
  while (n) {
    const ssize_t w = ::write(fd, p, n);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) return false;
    p += w;
    n -= static_cast<std::size_t>(w);
  }
  return true;
}

bool pwrite_all(int fd, const void* data, std::size_t n, off_t off) {
  const auto* p = static_cast<const unsigned char*>(data);
  while (n) {
    const ssize_t w = ::pwrite(fd, p, n, off);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) return false;
    p += w;
    n -= static_cast<std::size_t>(w);
    off += w;
  }
  return true;
}

// Reads up to n bytes at off; returns how many (fewer at the end of the file), -1 on error.
ssize_t pread_full(int fd, void* data, std::size_t n, off_t off) {
  auto* p = static_cast<unsigned char*>(data);
  std::size_t got = 0;
  while (got < n) {
    const ssize_t r = ::pread(fd, p + got, n - got, off + static_cast<off_t>(got));
    if (r < 0 && errno == EINTR) continue;
    if (r < 0) return -1;
    if (r == 0) break;
    got += static_cast<std::size_t>(r);
  }
  return static_cast<ssize_t>(got);
}

void put_u64(std::vector<unsigned char>& b, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) b.push_back(static_cast<unsigned char>(v >> (8 * i)));
}
void put_u32(std::vector<unsigned char>& b, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) b.push_back(static_cast<unsigned char>(v >> (8 * i)));
}
std::uint64_t get_u64(const unsigned char* p) {
  std::uint64_t v = 0;
  for (int i = 7; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}
std::uint32_t get_u32(const unsigned char* p) {
  std::uint32_t v = 0;
  for (int i = 3; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}
std::uint32_t crc(const unsigned char* p, std::size_t n) {
  return static_cast<std::uint32_t>(::crc32(0L, p, static_cast<uInt>(n)));
}

bool sync_folder_of(const std::string& path) {
  std::string dir = std::filesystem::path(path).parent_path().string();
  if (dir.empty()) dir = ".";
  const int d = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY);
  if (d < 0) return false;
  const bool ok = ::fsync(d) == 0;
  ::close(d);
  return ok;
}

struct Impl {
  int fd = -1;
  haddr_t eoa = 0, eof = 0;
  bool writable = false;
  std::string path, journal;
  int jfd = -1;
  std::uint64_t orig = 0;            // the file's length at open
  std::map<haddr_t, haddr_t> saved;  // [start, end) of the original bytes journaled
  dev_t dev = 0;
  ino_t ino = 0;
};

// Standard layout, H5FD_t first: libhdf5 hands back the H5FD_t pointer.
struct UndoFile {
  H5FD_t pub;
  Impl* impl;
};

Impl& impl(const H5FD_t* f) { return *reinterpret_cast<const UndoFile*>(f)->impl; }

// Saves the original bytes of [a, b) not saved yet (only below the length
// at open: what lies beyond is cut off by a rollback) and syncs them.
bool journal_range(Impl& f, haddr_t a, haddr_t b) {
  b = std::min<haddr_t>(b, f.orig);
  if (a >= b) return true;
  // The gaps of [a, b) between saved ranges.
  std::vector<std::pair<haddr_t, haddr_t>> gaps;
  haddr_t at = a;
  auto it = f.saved.upper_bound(a);
  if (it != f.saved.begin()) {
    auto prev = std::prev(it);
    if (prev->second > at) at = prev->second;
  }
  for (; at < b; ++it) {
    const haddr_t next = it == f.saved.end() ? b : std::min<haddr_t>(it->first, b);
    if (next > at) gaps.emplace_back(at, next);
    if (it == f.saved.end()) break;
    at = std::max(at, it->second);
  }
  for (const auto& [ga, gb] : gaps) {
    const std::size_t n = static_cast<std::size_t>(gb - ga);
    std::vector<unsigned char> rec;
    rec.reserve(n + 20);
    put_u64(rec, ga);
    put_u64(rec, n);
    rec.resize(16 + n);
    const ssize_t got = pread_full(f.fd, rec.data() + 16, n, static_cast<off_t>(ga));
    if (got != static_cast<ssize_t>(n)) {
      g_error = errno_text("cannot read the bytes to save from '" + f.path + "'");
      return false;
    }
    put_u32(rec, crc(rec.data(), rec.size()));
    if (!write_all(f.jfd, rec.data(), rec.size())) {
      g_error = errno_text("cannot write the undo journal '" + f.journal + "'");
      return false;
    }
    step();
    if (::fdatasync(f.jfd) != 0) {
      g_error = errno_text("cannot sync the undo journal '" + f.journal + "'");
      return false;
    }
    // Merge into the saved ranges.
    haddr_t s = ga, e = gb;
    auto lo = f.saved.lower_bound(s);
    if (lo != f.saved.begin() && std::prev(lo)->second >= s) --lo;
    while (lo != f.saved.end() && lo->first <= e) {
      s = std::min(s, lo->first);
      e = std::max(e, lo->second);
      lo = f.saved.erase(lo);
    }
    f.saved.emplace(s, e);
  }
  return true;
}

H5FD_t* undo_open(const char* name, unsigned flags, hid_t, haddr_t maxaddr) {
  if (!name || !*name || maxaddr == 0 || maxaddr == HADDR_UNDEF) return nullptr;
  auto f = std::make_unique<Impl>();
  f->path = name;
  f->writable = (flags & H5F_ACC_RDWR) != 0;
  int o = f->writable ? O_RDWR : O_RDONLY;
  if (flags & H5F_ACC_TRUNC) o |= O_TRUNC;
  if (flags & H5F_ACC_CREAT) o |= O_CREAT;
  if (flags & H5F_ACC_EXCL) o |= O_EXCL;
  f->fd = ::open(name, o | O_CLOEXEC, 0666);
  if (f->fd < 0) {
    g_error = errno_text("cannot open '" + f->path + "'");
    return nullptr;
  }
  struct stat st {};
  if (::fstat(f->fd, &st) != 0) {
    g_error = errno_text("cannot stat '" + f->path + "'");
    ::close(f->fd);
    return nullptr;
  }
  f->eof = static_cast<haddr_t>(st.st_size);
  f->orig = static_cast<std::uint64_t>(st.st_size);
  f->dev = st.st_dev;
  f->ino = st.st_ino;
  if (f->writable) {
    // The journal is made whole (header synced, lock held) under a private
    // name, then linked to its real name: a journal seen under that name
    // always has its header, and a second writer's link fails (EEXIST).
    f->journal = undo_journal_path(f->path);
    const std::string tmp = f->journal + ".tmp-" + std::to_string(::getpid());
    f->jfd = ::open(tmp.c_str(), O_RDWR | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    bool ok = f->jfd >= 0 && ::flock(f->jfd, LOCK_EX | LOCK_NB) == 0;
    if (ok) {
      std::vector<unsigned char> h(kMagic, kMagic + 8);
      put_u64(h, f->orig);
      put_u32(h, crc(h.data(), h.size()));
      ok = write_all(f->jfd, h.data(), h.size()) && ::fsync(f->jfd) == 0;
    }
    if (!ok) {
      g_error = errno_text("cannot write the undo journal '" + tmp + "'");
    } else if (::link(tmp.c_str(), f->journal.c_str()) != 0) {
      g_error = errno == EEXIST ? "an undo journal '" + f->journal +
                                      "' exists: another process is appending, or an "
                                      "interrupted append was not rolled back"
                                : errno_text("cannot create the undo journal '" + f->journal + "'");
      ok = false;
    }
    ::unlink(tmp.c_str());
    if (ok) ok = sync_folder_of(f->journal);
    if (!ok) {
      if (f->jfd >= 0) ::close(f->jfd);
      ::close(f->fd);
      return nullptr;
    }
  }
  auto* u = new UndoFile{};
  u->impl = f.release();
  return &u->pub;
}

herr_t undo_close(H5FD_t* file) {
  auto* u = reinterpret_cast<UndoFile*>(file);
  Impl* f = u->impl;
  herr_t rc = 0;
  if (f->writable) {
    if (::fsync(f->fd) != 0) {
      g_error = errno_text("cannot sync '" + f->path + "'");
      rc = -1;
    } else if (g_commit == f->path) {
      // The commit: the appended file is on disk, so its journal goes
      // (while its lock is still held, so no reader rolls back a
      // finished append).
      if (::unlink(f->journal.c_str()) != 0 || !sync_folder_of(f->journal)) {
        g_error = errno_text("cannot remove the undo journal '" + f->journal + "'");
        rc = -1;
      }
    }
    g_commit.clear();
    ::close(f->jfd);
  }
  if (::close(f->fd) != 0) rc = -1;
  delete f;
  delete u;
  return rc;
}

int undo_cmp(const H5FD_t* a, const H5FD_t* b) {
  const Impl &x = impl(a), &y = impl(b);
  if (x.dev != y.dev) return x.dev < y.dev ? -1 : 1;
  if (x.ino != y.ino) return x.ino < y.ino ? -1 : 1;
  return 0;
}

herr_t undo_query(const H5FD_t*, unsigned long* flags) {
  if (flags)
    *flags = H5FD_FEAT_AGGREGATE_METADATA | H5FD_FEAT_ACCUMULATE_METADATA | H5FD_FEAT_DATA_SIEVE |
             H5FD_FEAT_AGGREGATE_SMALLDATA;
  return 0;
}

haddr_t undo_get_eoa(const H5FD_t* file, H5FD_mem_t) { return impl(file).eoa; }
herr_t undo_set_eoa(H5FD_t* file, H5FD_mem_t, haddr_t addr) {
  impl(file).eoa = addr;
  return 0;
}
haddr_t undo_get_eof(const H5FD_t* file, H5FD_mem_t) { return impl(file).eof; }

herr_t undo_get_handle(H5FD_t* file, hid_t, void** handle) {
  if (!handle) return -1;
  *handle = &impl(file).fd;
  return 0;
}

herr_t undo_read(H5FD_t* file, H5FD_mem_t, hid_t, haddr_t addr, size_t size, void* buf) {
  Impl& f = impl(file);
  if (addr == HADDR_UNDEF || addr + size < addr) return -1;
  const ssize_t got = pread_full(f.fd, buf, size, static_cast<off_t>(addr));
  if (got < 0) {
    g_error = errno_text("cannot read '" + f.path + "'");
    return -1;
  }
  // Past the end of the file: zeros, as libhdf5 expects.
  std::memset(static_cast<unsigned char*>(buf) + got, 0, size - static_cast<std::size_t>(got));
  return 0;
}

herr_t undo_write(H5FD_t* file, H5FD_mem_t, hid_t, haddr_t addr, size_t size, const void* buf) {
  Impl& f = impl(file);
  if (!f.writable || addr == HADDR_UNDEF || addr + size < addr) return -1;
  step();
  if (!journal_range(f, addr, addr + size)) return -1;
  if (!pwrite_all(f.fd, buf, size, static_cast<off_t>(addr))) {
    g_error = errno_text("cannot write '" + f.path + "'");
    return -1;
  }
  f.eof = std::max<haddr_t>(f.eof, addr + size);
  return 0;
}

herr_t undo_truncate(H5FD_t* file, hid_t, hbool_t) {
  Impl& f = impl(file);
  if (!f.writable || f.eoa == f.eof) return 0;
  if (f.eoa < f.orig && !journal_range(f, f.eoa, f.eof)) return -1;
  if (::ftruncate(f.fd, static_cast<off_t>(f.eoa)) != 0) {
    g_error = errno_text("cannot truncate '" + f.path + "'");
    return -1;
  }
  f.eof = f.eoa;
  return 0;
}

herr_t undo_lock(H5FD_t* file, hbool_t rw) {
  if (::flock(impl(file).fd, (rw ? LOCK_EX : LOCK_SH) | LOCK_NB) != 0) {
    if (errno == ENOSYS) return 0;  // a file system without locks
    g_error = errno_text("cannot lock '" + impl(file).path + "'");
    return -1;
  }
  return 0;
}

herr_t undo_unlock(H5FD_t* file) {
  if (::flock(impl(file).fd, LOCK_UN) != 0 && errno != ENOSYS) return -1;
  return 0;
}

H5FD_class_t make_class() {
  H5FD_class_t c{};
  c.name = "amflow_undo";
  c.maxaddr = (static_cast<haddr_t>(1) << 62) - 1;
  c.fc_degree = H5F_CLOSE_WEAK;
  c.open = undo_open;
  c.close = undo_close;
  c.cmp = undo_cmp;
  c.query = undo_query;
  c.get_eoa = undo_get_eoa;
  c.set_eoa = undo_set_eoa;
  c.get_eof = undo_get_eof;
  c.get_handle = undo_get_handle;
  c.read = undo_read;
  c.write = undo_write;
  c.truncate = undo_truncate;
  c.lock = undo_lock;
  c.unlock = undo_unlock;
  const H5FD_mem_t map[H5FD_MEM_NTYPES] = H5FD_FLMAP_DICHOTOMY;
  std::copy(map, map + H5FD_MEM_NTYPES, c.fl_map);
  return c;
}

hid_t driver_id() {
  static const H5FD_class_t cls = make_class();
  static hid_t id = -1;
  static std::once_flag once;
  std::call_once(once, [] { id = H5FDregister(&cls); });
  if (id < 0) throw std::runtime_error("libhdf5 refused amflow's undo-journal file driver");
  return id;
}

}  // namespace

std::string undo_journal_path(const std::string& path) { return path + ".undo"; }

hid_t undo_fapl() {
  const hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
  if (fapl < 0 || H5Pset_driver(fapl, driver_id(), nullptr) < 0) {
    if (fapl >= 0) H5Pclose(fapl);
    throw std::runtime_error("cannot make a file-access list with the undo-journal driver");
  }
  return fapl;
}

void arm_commit(const std::string& path) { g_commit = path; }

std::string take_driver_error() {
  std::string e;
  e.swap(g_error);
  return e;
}

bool roll_back_interrupted_append(const std::string& path) {
  const std::string jpath = undo_journal_path(path);
  const int jfd = ::open(jpath.c_str(), O_RDWR | O_CLOEXEC);
  if (jfd < 0) {
    if (errno == ENOENT) return false;
    throw std::runtime_error(errno_text("cannot open the undo journal '" + jpath + "'"));
  }
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } jclose{jfd};
  if (::flock(jfd, LOCK_EX | LOCK_NB) != 0) {
    if (errno == EWOULDBLOCK)
      throw std::runtime_error("another process is appending to it (its undo journal '" + jpath +
                               "' is locked); try again when it has finished");
    throw std::runtime_error(errno_text("cannot lock the undo journal '" + jpath + "'"));
  }
  // A writer that committed meanwhile removed the journal we opened.
  struct stat js {}, ps {};
  if (::fstat(jfd, &js) != 0 || ::stat(jpath.c_str(), &ps) != 0 || js.st_ino != ps.st_ino ||
      js.st_dev != ps.st_dev)
    return false;
  std::vector<unsigned char> j;
  {
    unsigned char buf[65536];
    for (off_t off = 0;;) {
      const ssize_t r = pread_full(jfd, buf, sizeof buf, off);
      if (r < 0) throw std::runtime_error(errno_text("cannot read the undo journal '" + jpath + "'"));
      j.insert(j.end(), buf, buf + r);
      off += r;
      if (static_cast<std::size_t>(r) < sizeof buf) break;
    }
  }
  if (j.size() < kHeaderBytes || std::memcmp(j.data(), kMagic, 8) != 0 ||
      get_u32(j.data() + 16) != crc(j.data(), 16))
    throw std::runtime_error("the undo journal '" + jpath +
                             "' has no valid header: it is not amflow's, or is damaged, and the "
                             "file may hold a half-written demonstration");
  const std::uint64_t orig = get_u64(j.data() + 8);
  const int fd = ::open(path.c_str(), O_RDWR | O_CLOEXEC);
  if (fd < 0) {
    if (errno != ENOENT)
      throw std::runtime_error(errno_text("cannot open '" + path + "' to roll back its append"));
    ::unlink(jpath.c_str());  // nothing left to restore
    return false;
  }
  Closer fclose_{fd};
  std::size_t at = kHeaderBytes;
  while (at + 20 <= j.size()) {
    const std::uint64_t off = get_u64(j.data() + at), n = get_u64(j.data() + at + 8);
    if (n > j.size() - at - 20) break;  // torn: its overwrite never happened
    const std::size_t end = at + 16 + static_cast<std::size_t>(n);
    if (get_u32(j.data() + end) != crc(j.data() + at, 16 + n)) break;
    if (!pwrite_all(fd, j.data() + at + 16, static_cast<std::size_t>(n), static_cast<off_t>(off)))
      throw std::runtime_error(errno_text("cannot write '" + path + "' to roll back its append"));
    at = end + 4;
  }
  if (::ftruncate(fd, static_cast<off_t>(orig)) != 0 || ::fsync(fd) != 0)
    throw std::runtime_error(errno_text("cannot restore the length of '" + path + "'"));
  if (::unlink(jpath.c_str()) != 0 || !sync_folder_of(jpath))
    throw std::runtime_error(errno_text("cannot remove the undo journal '" + jpath + "'"));
  return true;
}

void crash_after_driver_steps(int n) {
  g_steps = 0;
  g_crash_after = n;
}

}  // namespace amflow::policy::detail
