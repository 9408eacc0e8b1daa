// The run's ergonomic verdict for the terminal (docs/ergonomics.md "In the runtime"): per manikin,
// the worst frame of the run for each standard method, what it means (action level, risk, the
// strength design and upper limits, the NIOSH L4/L5 limits) and where it occurred.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

#include "runtime/state.hpp"

namespace marionette::runtime {

// The worst of each standard method over a set of frames, and where (the frame's index in the run
// and its manikin): the run's verdict takes it per manikin over the run, each operation's line in
// the terminal over the operation's frames (runtime/run_command.cpp).
struct ErgonomicPeaks {
  struct Where {
    std::size_t frame = 0;
    std::uint32_t manikin = 0;
  };
  bool any = false;
  int rula = 0, rula_action = 0;  // the worse side's grand score and its action level
  std::string rula_side;          // "right" / "left"
  Where rula_at;
  int reba = 0;
  std::string reba_risk;  // "negligible" ... "very high"
  Where reba_at;
  // The lowest percent capable, the joint that limits it, and where (101 %: no frame).
  struct Capable {
    double percent = 101.0;
    std::string joint;
    Where at;
  };
  Capable capable;         // of the manikin's own population
  std::string population;  // "men" / "women"
  // Women's strengths against the loads of a manikin that is a man: over the frames of men only.
  Capable capable_men_as_women;
  // Women's figure: for a woman her own, for a man capable_men_as_women.
  const Capable& women() const { return population == "women" ? capable : capable_men_as_women; }
  double l4l5 = -1.0;  // N
  Where l4l5_at;
  // Frame `frame`'s assessment of manikin `manikin`; a later frame replaces a peak only when worse.
  void add(const ErgonomicsFrame& e, std::size_t frame, std::uint32_t manikin);
};

// The peaks of manikin `manikin` (every manikin when nullopt) over frames [first, end) of the run.
ErgonomicPeaks ergonomic_peaks(const RunState& st, std::size_t first, std::size_t end,
                               std::optional<std::uint32_t> manikin = std::nullopt);

// "[5] move_along, frame 53": the operation and the index of frame `frame` of the run.
std::string frame_label(const RunState& st, std::size_t frame);

// The verdict block ("ergonomic verdict (worst frame of the run):\n  RULA 7 ..."), "" when no frame
// has an assessment (a cable study, a run stopped before its first frame).
std::string ergonomic_verdict(const RunState& st);

}  // namespace marionette::runtime
