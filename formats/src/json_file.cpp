#include "autogdm/formats/json_file.hpp"

#include "autogdm/formats/atomic_file.hpp"
#include "autogdm/formats/error.hpp"

namespace autogdm {

Json read_json_file(const std::filesystem::path& path) {
  std::string text = read_file_bytes(path);
  try {
    return Json::parse(text);
  } catch (const Json::exception& e) {  // a syntax error, or a number that overflows a double
    throw Error(path.string() + ": not valid JSON: " + e.what());
  }
}

void write_json_file(const std::filesystem::path& path, const Json& value) {
  write_file_atomic(path, value.dump(2) + "\n");
}

}  // namespace autogdm
