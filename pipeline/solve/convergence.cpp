#include "convergence.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <regex>

#include "autogdm/formats/atomic_file.hpp"
#include "autogdm/formats/error.hpp"
#include "autogdm/formats/number_format.hpp"

namespace autogdm {

const std::vector<std::string>& gated_residual_fields() {
  static const std::vector<std::string> fields = {"p", "Ux", "Uy", "k", "epsilon"};
  return fields;
}

ConvergenceMonitor::ConvergenceMonitor(const ConvergenceSettings& settings,
                                       std::vector<uint8_t> free_mask)
    : s_(settings), free_(std::move(free_mask)) {
  if (s_.check_every < 1) throw Error("convergence check interval must be at least 1 iteration");
  if (s_.window < s_.check_every || s_.window % s_.check_every != 0) {
    throw Error("the field-change window (" + std::to_string(s_.window) +
                " iterations) must be a multiple of the check interval (" +
                std::to_string(s_.check_every) + ")");
  }
}

double ConvergenceMonitor::change_against(const std::vector<float>& now,
                                          const std::vector<float>& before) const {
  double diff = 0, norm = 0;
  for (size_t c = 0; c < free_.size(); ++c) {
    if (!free_[c]) continue;
    for (size_t a = 0; a < 3; ++a) {
      double u = now[3 * c + a], d = u - double(before[3 * c + a]);
      diff += d * d;
      norm += u * u;
    }
  }
  if (norm <= 0) return diff > 0 ? std::numeric_limits<double>::infinity() : 0.0;
  return std::sqrt(diff / norm);
}

bool ConvergenceMonitor::residuals_below(const std::map<std::string, double>& residuals) const {
  for (const std::string& f : gated_residual_fields()) {
    auto it = residuals.find(f);
    // A field the solver does not solve (none here) cannot hold the verdict back.
    if (it != residuals.end() && !(it->second < s_.residual)) return false;
  }
  return true;
}

double ConvergenceMonitor::change_at(int iteration) const {
  for (auto it = history_.rbegin(); it != history_.rend(); ++it) {
    if (it->iteration == iteration) return it->field_change;
    if (it->iteration < iteration) break;
  }
  return -1;
}

bool ConvergenceMonitor::add(int iteration, std::vector<float> frame,
                             const std::map<std::string, double>& residuals) {
  if (frame.size() != 3 * free_.size())
    throw Error("convergence check: a field of " + std::to_string(frame.size() / 3) +
                " cells for a grid of " + std::to_string(free_.size()));
  if (done() || iteration <= last_iteration_) return done();
  Check check;
  check.iteration = iteration;
  check.residuals = residuals;
  // The largest change against every field kept from the last `window` iterations (the one
  // `window` back, or the nearest older one when a write was missed, and those in between): a
  // flow flapping with the window's period does not look still.
  bool full = false;
  double largest = 0;
  for (auto it = recent_.rbegin(); it != recent_.rend(); ++it) {
    largest = std::max(largest, change_against(frame, it->second));
    if (it->first <= iteration - s_.window) {
      full = true;
      break;
    }
  }
  if (full) check.field_change = largest;
  history_.push_back(check);
  last_iteration_ = iteration;
  recent_[iteration] = frame;
  while (recent_.size() > 1 && std::next(recent_.begin())->first <= iteration - s_.window)
    recent_.erase(recent_.begin());
  last_ = std::move(frame);

  if (state_ == "averaging") {
    averaged_.push_back(last_);
    averaged_iterations_.push_back(iteration);
    if (iteration >= average_start_ + s_.average_iterations) {
      settle_average();
      return true;
    }
    return false;
  }
  bool small = check.field_change >= 0 && check.field_change < s_.field_tolerance;
  if (small && residuals_below(residuals)) {
    state_ = "converged";
    return true;
  }
  double past = change_at(iteration - s_.window);
  bool stuck = iteration >= s_.unsteady_after && check.field_change >= s_.field_tolerance &&
               past > 0 && check.field_change > s_.decay * past;
  not_decaying_ = stuck ? not_decaying_ + 1 : 0;
  if (not_decaying_ >= 2) {
    if (!s_.average_unsteady) {
      state_ = "unsteady";
      return true;
    }
    // The window opens with the two checks that gave the verdict (the flow was already not
    // settling there) and holds `average_iterations` of snapshots, one per check: (start, start +
    // average]: as many snapshots as a window opened after the verdict, two checks fewer to run.
    state_ = "averaging";
    detected_at_ = iteration;
    int previous = history_[history_.size() - 2].iteration;
    average_start_ = previous - s_.check_every;
    auto kept = recent_.find(previous);
    if (kept != recent_.end()) {
      averaged_.push_back(kept->second);
      averaged_iterations_.push_back(previous);
    }
    averaged_.push_back(last_);
    averaged_iterations_.push_back(iteration);
    if (iteration >= average_start_ + s_.average_iterations) {
      settle_average();
      return true;
    }
  }
  return false;
}

void ConvergenceMonitor::settle_average() {
  size_t n = averaged_.size(), cells = last_.size();
  mean_.assign(cells, 0.0f);
  std::vector<double> sum(cells, 0.0), first(cells, 0.0), second(cells, 0.0);
  for (size_t k = 0; k < n; ++k) {
    std::vector<double>& half = k < n / 2 ? first : second;
    for (size_t c = 0; c < cells; ++c) {
      sum[c] += averaged_[k][c];
      half[c] += averaged_[k][c];
    }
  }
  std::vector<float> a(cells), b(cells);
  size_t n1 = n / 2, n2 = n - n / 2;
  for (size_t c = 0; c < cells; ++c) {
    mean_[c] = float(sum[c] / double(n));
    a[c] = n1 ? float(first[c] / double(n1)) : 0.0f;
    b[c] = float(second[c] / double(n2));
  }
  // How much the mean itself moves: the first half's mean against the second half's.
  average_change_ = n1 ? change_against(b, a) : -1;
  averaged_.clear();
  state_ = "unsteady";
}

void ConvergenceMonitor::finish() {
  if (state_ == "averaging") {
    if (averaged_.size() >= 2) {
      settle_average();
      return;
    }
    averaged_.clear();
  }
  if (state_ == "running" || state_ == "averaging") state_ = "capped";
}

const std::vector<float>& ConvergenceMonitor::result() const {
  return state_ == "unsteady" && !mean_.empty() ? mean_ : last_;
}

Json ConvergenceMonitor::to_json() const {
  Json history = Json::array();
  for (const Check& c : history_) {
    Json entry = {{"iteration", c.iteration}, {"residuals", c.residuals}};
    entry["field_change"] = c.field_change >= 0 ? Json(c.field_change) : Json(nullptr);
    history.push_back(entry);
  }
  Json out = {{"state", state_},
              {"iterations", last_iteration_},
              {"settings",
               {{"check_every", s_.check_every},
                {"window", s_.window},
                {"field_tolerance", s_.field_tolerance},
                {"residual", s_.residual},
                {"gated_residuals", gated_residual_fields()},
                {"max_iterations", s_.max_iterations},
                {"unsteady_after", s_.unsteady_after},
                {"decay", s_.decay},
                {"average_iterations", s_.average_iterations}}},
              {"history", history}};
  if (!history_.empty()) {
    const Check& last = history_.back();
    out["field_change"] = last.field_change >= 0 ? Json(last.field_change) : Json(nullptr);
    out["residuals"] = last.residuals;
  }
  if (state_ == "unsteady") {
    Json u = {{"detected_at", detected_at_ >= 0 ? detected_at_ : last_iteration_}};
    if (!averaged_iterations_.empty()) {
      u["action"] = "averaged";
      u["averaged_iterations"] = {averaged_iterations_.front(), averaged_iterations_.back()};
      u["snapshots"] = averaged_iterations_.size();
      u["mean_half_change"] = average_change_;
    } else {
      u["action"] = "last field kept (--unsteady stop)";
    }
    out["unsteady"] = u;
  }
  return out;
}

void plot_convergence(const std::filesystem::path& path, const Json& convergence) {
  const Json& history = convergence["history"];
  int w = 760, h = 440, left = 70, right = 150, top = 36, bottom = 46;
  cv::Mat img(h, w, CV_8UC3, cv::Scalar(255, 255, 255));
  double lo = 1e-6, hi = 1.0;
  int last = std::max(1, convergence.value("iterations", 1));
  auto px = [&](double it) { return left + int(it / last * (w - left - right)); };
  auto py = [&](double v) {
    double l = std::log10(std::clamp(v, lo, hi));
    return top + int((std::log10(hi) - l) / (std::log10(hi) - std::log10(lo)) * (h - top - bottom));
  };
  cv::rectangle(img, {left, top}, {w - right, h - bottom}, cv::Scalar(0, 0, 0), 1);
  for (int e = 0; e >= -6; --e) {
    double v = std::pow(10.0, e);
    cv::line(img, {left, py(v)}, {w - right, py(v)}, cv::Scalar(225, 225, 225), 1);
    cv::putText(img, "1e" + std::to_string(e), {20, py(v) + 4}, cv::FONT_HERSHEY_SIMPLEX, 0.4,
                cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
  for (int t = 0; t <= 4; ++t) {
    int it = int(std::lround(double(last) * t / 4));
    cv::putText(img, std::to_string(it), {px(it) - 10, h - bottom + 18}, cv::FONT_HERSHEY_SIMPLEX,
                0.4, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
  struct Series {
    std::string name;
    cv::Scalar colour;
  };
  std::vector<Series> series = {
      {"field change", cv::Scalar(0, 0, 0)}, {"p", cv::Scalar(40, 40, 220)},
      {"Ux", cv::Scalar(200, 120, 40)},      {"Uy", cv::Scalar(40, 160, 40)},
      {"Uz", cv::Scalar(180, 180, 180)},     {"k", cv::Scalar(160, 60, 160)},
      {"epsilon", cv::Scalar(40, 160, 200)}};
  const Json& settings = convergence["settings"];
  double tol = settings.value("field_tolerance", 0.005), res = settings.value("residual", 1e-3);
  cv::line(img, {left, py(tol)}, {w - right, py(tol)}, cv::Scalar(0, 0, 0), 1, cv::LINE_4);
  cv::line(img, {left, py(res)}, {w - right, py(res)}, cv::Scalar(40, 40, 220), 1, cv::LINE_4);
  for (size_t s = 0; s < series.size(); ++s) {
    cv::Point previous(-1, -1);
    for (const Json& c : history) {
      double v = -1;
      if (s == 0) {
        if (c["field_change"].is_number()) v = c["field_change"].get<double>();
      } else if (c["residuals"].contains(series[s].name)) {
        v = c["residuals"][series[s].name].get<double>();
      }
      if (!(v > 0) || !std::isfinite(v)) {
        previous = {-1, -1};
        continue;
      }
      cv::Point p(px(c["iteration"].get<double>()), py(v));
      if (previous.x >= 0)
        cv::line(img, previous, p, series[s].colour, s == 0 ? 2 : 1, cv::LINE_AA);
      cv::circle(img, p, 2, series[s].colour, cv::FILLED);
      previous = p;
    }
    cv::putText(img, series[s].name, {w - right + 12, top + 14 + 18 * int(s)},
                cv::FONT_HERSHEY_SIMPLEX, 0.45, series[s].colour, 1, cv::LINE_AA);
  }
  cv::putText(img,
              "solve: " + convergence.value("state", std::string("?")) + " after " +
                  std::to_string(last) + " iterations (lines: tolerances)",
              {left, 24}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  cv::putText(img, "iteration", {w / 2 - 60, h - 10}, cv::FONT_HERSHEY_SIMPLEX, 0.45,
              cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  std::vector<uchar> png;
  if (!cv::imencode(".png", img, png)) throw Error(path.string() + ": PNG encoding failed");
  write_file_atomic(path, std::string(png.begin(), png.end()));
}

}  // namespace autogdm
