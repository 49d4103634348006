// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/os/output.hpp"

#include <dirent.h>
#include <signal.h>
#include <fcntl.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <climits>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <memory>
#include <map>
#include <optional>
#include <set>
#include <unordered_map>

#include "tsm/os/cleanup.hpp"
#include "tsm/base/errors.hpp"

namespace tsm {

namespace {

enum class Way { descriptor, direct, atomic };

struct Target {
  Way way = Way::atomic;
  std::string path;       // the file finally written (after following links)
  int fd = -1;            // Way::descriptor
  bool exists = false;
  struct stat st {};      // when exists
  bool character_device = false;
};

bool starts_with(const std::string& s, const std::string& prefix) { return s.compare(0, prefix.size(), prefix) == 0; }

// /dev/stdout, /dev/fd/N, /proc/self/fd/N (and this process's /proc/PID/fd/N): the
// descriptor they name in this process.
std::optional<int> descriptor_of(const std::string& p) {
  if (p == "-" || p == "/dev/stdout") return 1;
  if (p == "/dev/stderr") return 2;
  std::string rest;
  const std::string own = "/proc/" + std::to_string(::getpid()) + "/fd/";
  for (const std::string& prefix : {std::string("/dev/fd/"), std::string("/proc/self/fd/"),
                                   std::string("/proc/thread-self/fd/"), own})
    if (starts_with(p, prefix)) rest = p.substr(prefix.size());
  if (rest.empty()) return std::nullopt;
  int fd = -1;
  const auto r = std::from_chars(rest.data(), rest.data() + rest.size(), fd);
  if (r.ec != std::errc() || r.ptr != rest.data() + rest.size() || fd < 0) return std::nullopt;
  return fd;
}

[[noreturn]] void fail(const std::string& path, const std::string& reason) {
  throw RunError("cannot write " + path + ": " + reason);
}

Target resolve(const std::string& path) {
  if (path.empty()) throw UsageError("an output path is empty");
  Target target;
  std::string p = path;
  for (int hops = 0;; ++hops) {
    if (hops > 40) fail(path, "too many levels of symbolic links");
    if (const auto fd = descriptor_of(p)) {
      target.way = Way::descriptor;
      target.fd = *fd;
      target.path = path;
      if (::fstat(*fd, &target.st) != 0) fail(path, "descriptor " + std::to_string(*fd) + " is not open");
      target.exists = true;
      return target;
    }
    struct stat st {};
    if (::lstat(p.c_str(), &st) != 0) {
      if (errno != ENOENT) fail(path, std::strerror(errno));
      target.way = Way::atomic;  // a new file (or a dangling link's target)
      target.path = p;
      return target;
    }
    if (S_ISLNK(st.st_mode)) {
      std::string link(PATH_MAX, '\0');
      const ssize_t n = ::readlink(p.c_str(), link.data(), link.size());
      if (n < 0) fail(path, std::strerror(errno));
      link.resize(static_cast<std::size_t>(n));
      if (link.empty() || link[0] != '/') {
        const std::string folder = std::filesystem::path(p).parent_path().string();
        if (!folder.empty()) link = folder + "/" + link;
      }
      p = link;
      continue;
    }
    target.path = p;
    target.exists = true;
    target.st = st;
    if (S_ISREG(st.st_mode)) {
      target.way = Way::atomic;
    } else if (S_ISDIR(st.st_mode)) {
      fail(path, "is a folder, expected a file");
    } else if (S_ISBLK(st.st_mode)) {
      fail(path, "is a block device; tsm writes regular files, character devices, FIFOs and sockets only");
    } else {
      target.way = Way::direct;  // character device, FIFO, socket
      target.character_device = S_ISCHR(st.st_mode);
    }
    return target;
  }
}

// The names under which a target may be staged twice: its descriptor, its inode, its
// absolute path. Two targets are the same file when they share one.
std::vector<std::string> names_of(const Target& t) {
  std::vector<std::string> names;
  if (t.way == Way::descriptor) names.push_back("fd:" + std::to_string(t.fd));
  if (t.exists) names.push_back("inode:" + std::to_string(t.st.st_dev) + ":" + std::to_string(t.st.st_ino));
  if (t.way != Way::descriptor) {
    std::error_code ec;
    names.push_back("path:" + std::filesystem::absolute(t.path, ec).lexically_normal().string());
  }
  return names;
}

bool may_repeat(const Target& t) { return t.way == Way::direct && t.character_device; }

}  // namespace

void write_to_descriptor(int fd, std::string_view content, const std::string& path) {
  const char* data = content.data();
  std::size_t left = content.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, data, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      fail(path, std::strerror(errno));
    }
    data += n;
    left -= static_cast<std::size_t>(n);
  }
}

namespace {

// Removes `.BASE.tmp.PID.XXXXXX` files in `folder`, for each BASE of `bases`, whose
// process no longer exists. One scan of the folder however many outputs it holds.
void remove_stale_temporaries(const std::string& folder, const std::set<std::string>& bases) {
  DIR* dir = ::opendir(folder.c_str());
  if (!dir) return;
  const pid_t self = ::getpid();
  while (const dirent* entry = ::readdir(dir)) {
    // `.` BASE `.tmp.` PID `.` six characters (mkstemp's), read from the end.
    const std::string name = entry->d_name;
    if (name.size() < 14 || name[0] != '.' || name[name.size() - 7] != '.') continue;
    const std::string head = name.substr(0, name.size() - 7);  // `.BASE.tmp.PID`
    const std::size_t at = head.rfind(".tmp.");
    if (at == std::string::npos || at < 2 || !bases.count(head.substr(1, at - 1))) continue;
    const std::string digits = head.substr(at + 5);
    long pid = 0;
    const auto r = std::from_chars(digits.data(), digits.data() + digits.size(), pid);
    if (r.ec != std::errc() || r.ptr != digits.data() + digits.size() || pid <= 0 || pid == self) continue;
    if (::kill(static_cast<pid_t>(pid), 0) == 0 || errno != ESRCH) continue;  // alive, or not ours to judge
    const std::string full = folder + "/" + name;
    struct stat st {};
    if (::lstat(full.c_str(), &st) == 0 && S_ISREG(st.st_mode)) ::unlink(full.c_str());
  }
  ::closedir(dir);
}

// A complete temporary beside the target, not yet renamed: named (`temporary`), or
// still unnamed (`fd`, an O_TMPFILE file: nothing in the folder until commit links it,
// so that even SIGKILL during the write leaves nothing behind).
struct Staged {
  std::string temporary;
  int fd = -1;
  std::unique_ptr<TemporaryFileGuard> guard;
};

std::pair<std::string, std::string> folder_and_base(const Target& target) {
  const std::filesystem::path p(target.path);
  std::string folder = p.parent_path().string();
  return {folder.empty() ? "." : folder, p.filename().string()};
}

// The content, the target's mode (and owner, as root) and an fsync on `fd`.
void fill(int fd, const Target& target, std::string_view content, const std::string& shown) {
  write_to_descriptor(fd, content, shown);
  if (target.exists) {
    ::fchmod(fd, target.st.st_mode & 07777);
    if (::geteuid() == 0 && ::fchown(fd, target.st.st_uid, target.st.st_gid) != 0) {
      // Keeping the owner is a courtesy; the content and the mode are what matter.
    }
  } else {
    const mode_t mask = ::umask(0);
    ::umask(mask);
    ::fchmod(fd, 0666 & ~mask);
  }
  if (::fsync(fd) != 0) fail(shown, std::strerror(errno));
}

// An unnamed temporary in the target's folder (O_TMPFILE), filled; nullopt where the
// file system has none.
std::optional<Staged> write_unnamed(const Target& target, std::string_view content, const std::string& shown) {
#ifdef O_TMPFILE
  const int fd = ::open(folder_and_base(target).first.c_str(), O_TMPFILE | O_WRONLY | O_CLOEXEC, 0600);
  if (fd < 0) return std::nullopt;
  try {
    fill(fd, target, content, shown);
  } catch (...) {
    ::close(fd);
    throw;
  }
  Staged staged;
  staged.fd = fd;
  return staged;
#else
  (void)target, (void)content, (void)shown;
  return std::nullopt;
#endif
}

// Gives an unnamed temporary the usual name, `.BASE.tmp.PID.XXXXXX`, just before its
// rename; false when the system cannot link it (then a named one is written instead).
bool name_unnamed(Staged& staged, const Target& target) {
  const auto [folder, base] = folder_and_base(target);
  const std::string from = "/proc/self/fd/" + std::to_string(staged.fd);
  static unsigned counter = 0;
  for (int attempt = 0; attempt < 100; ++attempt) {
    char suffix[16];
    std::snprintf(suffix, sizeof suffix, "%06x", (++counter * 2654435761u + static_cast<unsigned>(attempt)) & 0xffffffu);
    const std::string name = folder + "/." + base + ".tmp." + std::to_string(::getpid()) + "." + suffix;
    if (::linkat(AT_FDCWD, from.c_str(), AT_FDCWD, name.c_str(), AT_SYMLINK_FOLLOW) == 0) {
      staged.temporary = name;
      staged.guard = std::make_unique<TemporaryFileGuard>(staged.temporary);
      ::close(staged.fd);
      staged.fd = -1;
      return true;
    }
    if (errno != EEXIST) break;
  }
  ::close(staged.fd);
  staged.fd = -1;
  return false;
}

Staged write_temporary(const Target& target, std::string_view content, const std::string& shown) {
  const auto [folder, base] = folder_and_base(target);
  Staged staged;
  staged.temporary = folder + "/." + base + ".tmp." + std::to_string(::getpid()) + ".XXXXXX";
  const int fd = ::mkstemp(staged.temporary.data());
  if (fd < 0) fail(shown, std::strerror(errno));
  staged.guard = std::make_unique<TemporaryFileGuard>(staged.temporary);
  try {
    fill(fd, target, content, shown);
  } catch (...) {
    ::close(fd);
    ::unlink(staged.temporary.c_str());
    throw;
  }
  if (::close(fd) != 0) {
    const std::string reason = std::strerror(errno);
    ::unlink(staged.temporary.c_str());
    fail(shown, reason);
  }
  return staged;
}

void write_direct(const Target& target, std::string_view content, const std::string& shown) {
  if (target.way == Way::descriptor) {
    if (target.fd == 1) {
      std::cout.flush();
      std::fflush(stdout);
    }
    write_to_descriptor(target.fd, content, shown);
    return;
  }
  int fd = -1;
  if (S_ISSOCK(target.st.st_mode)) {
    sockaddr_un address{};
    address.sun_family = AF_UNIX;
    if (target.path.size() >= sizeof address.sun_path) fail(shown, "socket path too long");
    std::memcpy(address.sun_path, target.path.c_str(), target.path.size() + 1);
    fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (fd < 0 || ::connect(fd, reinterpret_cast<const sockaddr*>(&address), sizeof address) != 0) {
      const std::string reason = std::strerror(errno);
      if (fd >= 0) ::close(fd);
      fail(shown, reason);
    }
  } else {
    fd = ::open(target.path.c_str(), O_WRONLY | O_NOCTTY | O_CLOEXEC);
    if (fd < 0) fail(shown, std::strerror(errno));
  }
  try {
    write_to_descriptor(fd, content, shown);
  } catch (...) {
    ::close(fd);
    throw;
  }
  ::close(fd);
}

}  // namespace

void OutputFiles::add(const std::string& path, std::string content) {
  const Target target = resolve(path);
  const std::vector<std::string> names = names_of(target);
  if (!may_repeat(target))
    for (const std::string& name : names)
      if (const auto it = names_.find(name); it != names_.end())
        throw UsageError("two outputs name the same file: " + entries_[it->second].path + " and " + path);
  for (const std::string& name : names) names_.emplace(name, entries_.size());
  entries_.push_back({path, std::move(content)});
}

void OutputFiles::commit() {
  std::vector<Target> targets;
  std::map<std::string, std::set<std::string>> folders;  // folder -> the outputs' names in it
  for (const Entry& e : entries_) {
    targets.push_back(resolve(e.path));
    if (targets.back().way == Way::atomic) {
      auto [folder, base] = folder_and_base(targets.back());
      folders[folder].insert(base);
    }
  }
  for (const auto& [folder, bases] : folders) remove_stale_temporaries(folder, bases);
  std::vector<Staged> staged(entries_.size());
  auto discard = [&](std::size_t from) {
    for (std::size_t k = from; k < staged.size(); ++k) {
      if (!staged[k].temporary.empty()) ::unlink(staged[k].temporary.c_str());
      if (staged[k].fd >= 0) ::close(staged[k].fd);
      staged[k].fd = -1;
    }
  };
  try {
    for (std::size_t k = 0; k < entries_.size(); ++k) {
      if (targets[k].way != Way::atomic) continue;
      std::optional<Staged> unnamed = write_unnamed(targets[k], entries_[k].content, entries_[k].path);
      staged[k] = unnamed ? std::move(*unnamed) : write_temporary(targets[k], entries_[k].content, entries_[k].path);
    }
  } catch (...) {
    discard(0);
    throw;
  }
  for (std::size_t k = 0; k < entries_.size(); ++k) {
    if (targets[k].way != Way::atomic) continue;
    if (staged[k].fd >= 0 && !name_unnamed(staged[k], targets[k])) {
      try {
        staged[k] = write_temporary(targets[k], entries_[k].content, entries_[k].path);
      } catch (...) {
        discard(k);
        throw;
      }
    }
    if (std::rename(staged[k].temporary.c_str(), targets[k].path.c_str()) != 0) {
      const std::string reason = std::strerror(errno);
      discard(k);
      fail(entries_[k].path, reason);
    }
    staged[k].temporary.clear();
  }
  for (std::size_t k = 0; k < entries_.size(); ++k)
    if (targets[k].way != Way::atomic) write_direct(targets[k], entries_[k].content, entries_[k].path);
  entries_.clear();
  names_.clear();
}

void write_output_file(const std::string& path, std::string_view content) {
  OutputFiles out;
  out.add(path, std::string(content));
  out.commit();
}

void require_distinct_outputs(const std::vector<std::pair<std::string, std::string>>& outputs) {
  std::unordered_map<std::string, std::string> seen;  // a name of a file -> the option that named it
  for (const auto& [option, path] : outputs) {
    if (path.empty()) continue;
    Target target;
    try {
      target = resolve(path);
    } catch (const RunError&) {
      continue;  // reported when the output is written
    }
    const std::vector<std::string> names = names_of(target);
    if (!may_repeat(target))
      for (const std::string& name : names)
        if (const auto it = seen.find(name); it != seen.end())
          throw UsageError(it->second + " and " + option + " name the same file (" + path +
                           "): give each output its own file");
    for (const std::string& name : names) seen.emplace(name, option);
  }
}

}  // namespace tsm
