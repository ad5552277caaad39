#pragma once

#include <filesystem>
#include <string_view>

namespace autogdm {

// A file that appears under its final name only when complete: bytes go to a temporary sibling
// and are renamed over the target on commit(). Destroying an uncommitted AtomicFile removes the
// temporary, so an interrupted stage never leaves a half-written output under the real name.
class AtomicFile {
 public:
  explicit AtomicFile(std::filesystem::path target);
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  ~AtomicFile();

  const std::filesystem::path& temp_path() const { return temp_; }
  const std::filesystem::path& target() const { return target_; }
  void write(std::string_view bytes);  // replaces the temporary's contents
  void commit();                       // fsync + rename onto the target

 private:
  std::filesystem::path target_;
  std::filesystem::path temp_;
  bool committed_ = false;
};

void write_file_atomic(const std::filesystem::path& target, std::string_view bytes);
// Durability: fsync of a file's data (throws naming it), and of a folder's entries (best effort:
// some file systems refuse to sync a folder), so a rename into place survives a power cut.
void fsync_file(const std::filesystem::path& path);
void fsync_folder(const std::filesystem::path& dir);
// rename(from, to), then fsync of the folder(s) that changed; throws naming both.
void durable_rename(const std::filesystem::path& from, const std::filesystem::path& to);
// Removes TARGET.tmp-PID siblings left by processes that no longer run (a killed stage), so a
// Ctrl-C leaves no lasting litter; a live process's temporary is left alone. Returns how many.
int sweep_stale_temporaries(const std::filesystem::path& target);
std::string read_file_bytes(const std::filesystem::path& path);
// The one rule for every file the tools read: it must be a regular file (a FIFO, a device or a
// folder would hang a reader or never end), checked by opening it without blocking and fstat;
// and, when max_bytes > 0, no larger than that. Throws Error naming the file and what it is.
void require_regular_file(const std::filesystem::path& path, unsigned long long max_bytes = 0);

}  // namespace autogdm
