#pragma once

#include <functional>
#include <string>
#include <vector>

namespace autogdm {

// Runs a program (looked up on PATH) and waits for it; the child dies with this process. With
// `on_line`, its stdout and stderr are streamed to it line by line and its stdin is /dev/null;
// without, its stdout goes to this process's stderr (a tool whose stdout holds its result).
// Returns the exit status (128 + N for signal N, 127 when it could not be started).
int run_child(const std::vector<std::string>& args,
              const std::function<void(const std::string&)>& on_line = {});

}  // namespace autogdm
