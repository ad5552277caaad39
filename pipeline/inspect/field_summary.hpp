#pragma once

#include <string>
#include <vector>

#include "autogdm/formats/field_file.hpp"

namespace autogdm {

struct FieldSummary {
  double min = 0, max = 0, mean = 0;
  double nonzero_fraction = 0;       // of free cells over all frames
  size_t frames_verified = 0;        // frames read back with their checksums intact
  std::vector<std::string> damaged;  // one message per frame that failed
};

// Reads every frame (which verifies every chunk's Fletcher-32 checksum) and summarises values;
// for wind files the values are speeds.
FieldSummary summarise_field(const FieldFile& file);

// The text `autogdm inspect` prints.
// The provenance is summarised (which stages, tool and solver) unless full_provenance.
std::string describe_field(const FieldFile& file, const FieldSummary& summary,
                           bool full_provenance = false);

}  // namespace autogdm
