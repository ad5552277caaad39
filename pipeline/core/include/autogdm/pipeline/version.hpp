#pragma once

namespace autogdm {
extern const char* const kAutogdmVersion;
}
