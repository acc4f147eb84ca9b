// Wall-clock phase timing for the summary (seconds).
#pragma once

#include <chrono>
#include <string>
#include <utility>
#include <vector>

namespace voxmesh {

// Seconds of wall clock since `start` (a steady_clock reading).
inline double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

class PhaseTimer {
 public:
  PhaseTimer() : start_(std::chrono::steady_clock::now()) {}
  // Close the current phase under `name` and start the next one.
  void lap(const std::string& name) {
    auto now = std::chrono::steady_clock::now();
    phases_.emplace_back(name, std::chrono::duration<double>(now - start_).count());
    start_ = now;
  }
  const std::vector<std::pair<std::string, double>>& phases() const { return phases_; }

 private:
  std::chrono::steady_clock::time_point start_;
  std::vector<std::pair<std::string, double>> phases_;
};

}  // namespace voxmesh
