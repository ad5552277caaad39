#pragma once

#include <filesystem>
#include <string>
#include <string_view>

namespace autogdm {

// SHA-256 (FIPS 180-4) as lowercase hex; used for provenance and up-to-date checks.
std::string sha256_hex(std::string_view bytes);
std::string sha256_file_hex(const std::filesystem::path& path);

}  // namespace autogdm
