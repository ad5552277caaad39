#include "field_summary.hpp"

#include <cmath>
#include <limits>

#include "autogdm/formats/error.hpp"
#include "autogdm/formats/number_format.hpp"

namespace autogdm {

FieldSummary summarise_field(const FieldFile& file) {
  FieldSummary s;
  const FieldMetadata& m = file.meta();
  double lo = std::numeric_limits<double>::infinity(), hi = -lo, sum = 0;
  size_t count = 0, nonzero = 0, free_count = 0;
  for (size_t k = 0; k < file.frame_count(); ++k) {
    std::vector<float> frame;
    try {
      frame = file.read_frame(k);
    } catch (const Error& e) {
      s.damaged.push_back(e.what());
      continue;
    }
    ++s.frames_verified;
    for (size_t c = 0; c < m.grid.cells(); ++c) {
      double v;
      if (m.kind == FieldKind::kWind) {
        v = std::sqrt(double(frame[3 * c]) * frame[3 * c] +
                      double(frame[3 * c + 1]) * frame[3 * c + 1] +
                      double(frame[3 * c + 2]) * frame[3 * c + 2]);
      } else {
        v = frame[c];
      }
      lo = std::min(lo, v);
      hi = std::max(hi, v);
      sum += v;
      ++count;
      if (m.occupancy[c] != kCellSolid) {
        ++free_count;
        nonzero += v != 0;
      }
    }
  }
  if (count > 0) {
    s.min = lo;
    s.max = hi;
    s.mean = sum / double(count);
  }
  s.nonzero_fraction = free_count ? double(nonzero) / double(free_count) : 0;
  return s;
}

namespace {
std::string num(double v) {
  return format_significant(v, 6);
}
}  // namespace

namespace {

std::string provenance_summary(const Json& p) {
  std::string out;
  auto add = [&](const std::string& text) { out += (out.empty() ? "" : "; ") + text; };
  if (p.contains("tool") && p["tool"].is_object())
    add(p["tool"].value("name", "?") + " " + p["tool"].value("version", "?"));
  if (p.contains("solver") && p["solver"].is_object()) {
    add("solver " + p["solver"].value("name", "?") + " " + p["solver"].value("version", "?") + " " +
        p["solver"].value("application", ""));
  }
  const Json* env = p.contains("environment") ? &p["environment"] : nullptr;
  if (!env && p.contains("wind") && p["wind"].contains("environment"))
    env = &p["wind"]["environment"];
  if (env && env->is_object()) {
    std::string stages;
    for (const auto& [name, record] : env->items()) stages += (stages.empty() ? "" : ", ") + name;
    add("stages " + stages);
  }
  for (const char* key : {"solve", "disperse"}) {
    if (p.contains(key)) add(std::string(key) + " options recorded");
  }
  if (out.empty()) out = p.dump();
  return out + " (--provenance prints it all)";
}

}  // namespace

std::string describe_field(const FieldFile& file, const FieldSummary& s, bool full_provenance) {
  const FieldMetadata& m = file.meta();
  const Grid3& g = m.grid;
  std::string out;
  out += file.path().string() + ": " + field_format_name(m.kind) + " format " +
         std::to_string(kFieldFormatMajor) + "." + std::to_string(file.format_minor()) + "\n";
  out += "grid: " + std::to_string(g.nx) + " x " + std::to_string(g.ny) + " x " +
         std::to_string(g.nz) + " cells (x, y, z) of " + num(g.cell) + " m, origin (" +
         num(g.origin[0]) + ", " + num(g.origin[1]) + ", " + num(g.origin[2]) + ") m, extent " +
         num(g.nx * g.cell) + " x " + num(g.ny * g.cell) + " x " + num(g.nz * g.cell) + " m\n";
  size_t counts[3] = {0, 0, 0};
  for (uint8_t v : m.occupancy) ++counts[v];
  out += "occupancy: " + std::to_string(counts[kCellFree]) + " free, " +
         std::to_string(counts[kCellSolid]) + " solid, " + std::to_string(counts[kCellOutlet]) +
         " outlet cells\n";
  const auto& t = file.times();
  out += "frames: " + std::to_string(t.size()) + ", t = " + num(t.front()) + " .. " +
         num(t.back()) + " s";
  if (t.size() > 1)
    out += " (mean step " + num((t.back() - t.front()) / double(t.size() - 1)) + " s)";
  out += "\n";
  std::string what = m.kind == FieldKind::kWind ? "wind speed [m/s]" : "concentration [ppm]";
  out += what + ": min " + num(s.min) + ", max " + num(s.max) + ", mean " + num(s.mean) +
         ", non-zero in " + num(100 * s.nonzero_fraction) + " % of free cells\n";
  out += "stored:";
  for (const DatasetStorage& d : file.storage()) {
    out += " " + d.name + " " + num(double(d.raw_bytes) / 1e6) + " MB raw -> " +
           num(double(d.stored_bytes) / 1e6) + " MB";
    if (d.stored_bytes > 0)
      out += " (" + format_significant(double(d.raw_bytes) / double(d.stored_bytes), 3) + "x)";
    out += ";";
  }
  out.back() = '\n';
  if (s.damaged.empty()) {
    out +=
        "checksums: all " + std::to_string(s.frames_verified) + " frames verified (Fletcher-32)\n";
  } else {
    out += "checksums: " + std::to_string(s.damaged.size()) + " of " +
           std::to_string(file.frame_count()) + " frames DAMAGED:\n";
    for (const std::string& d : s.damaged) out += "  " + d + "\n";
  }
  if (m.kind == FieldKind::kGas) {
    out += "gas: " + (m.gas.empty() ? std::string("(unnamed)") : m.gas) + "; sources:";
    if (m.sources.empty()) out += " none recorded";
    for (const GasSource& src : m.sources) {
      out += " " + src.shape + " at (" + num(src.position[0]) + ", " + num(src.position[1]) + ", " +
             num(src.position[2]) + ") m";
    }
    out += "\nrelease: " + m.release.dump() + "\n";
  }
  out +=
      "provenance: " + (full_provenance ? m.provenance.dump(2) : provenance_summary(m.provenance)) +
      "\n";
  return out;
}

}  // namespace autogdm
