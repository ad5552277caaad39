#pragma once

#include <span>
#include <vector>

#include "controller.hpp"

namespace autogdm::test {

// Flies every agent with a fixed body-frame velocity and keeps what it saw.
class Constant : public Controller {
 public:
  explicit Constant(Vec2 v) : v_(v) {}
  void begin(const RunInfo& info) override { info_ = info; }
  void step(std::span<const Observation> obs, std::span<Command> out) override {
    for (size_t a = 0; a < obs.size(); ++a) {
      seen.push_back(obs[a]);
      out[a].velocity = v_;
    }
  }
  RunInfo info_;
  std::vector<Observation> seen;

 private:
  Vec2 v_;
};

}  // namespace autogdm::test
