#pragma once

#include <filesystem>

namespace autogdm {

// Temporary files (TARGET.tmp-PID of AtomicFile and FieldWriter) that are removed when the process
// is ended by SIGINT (Ctrl-C), SIGTERM or SIGHUP, so an interrupted stage leaves nothing half
// written behind; the signal then ends the process as it would have. The handlers are installed
// on the first registration, only for signals whose disposition is still the default. Files left
// by a process killed otherwise (SIGKILL, a crash) are swept by the next writer of the same target
// (sweep_stale_temporaries). Up to 64 files at a time are tracked; more are swept later only.
void track_temporary(const std::filesystem::path& path);
void untrack_temporary(const std::filesystem::path& path);

}  // namespace autogdm
