#pragma once

// Text helpers shared by the head-motion readers (CSV, TRC, BVH). Internal to pettwin_sim.

#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "pettwin/common/stop.h"

namespace pettwin::sim::text {

// The file's lines without their terminators; LF, CRLF and a mix of both are accepted. Throws
// HeadMotionError when the file cannot be read, common::Stopped when `stop` asks.
std::vector<std::string> ReadLines(const std::filesystem::path& path,
                                   const common::StopRequest& stop);

// Throws common::Stopped ("reading FILE") when `stop` asks, every common::kStopPollEvery lines.
void PollStop(const common::StopRequest& stop, std::size_t line, const std::string& file);

std::string_view Trim(std::string_view text);  // spaces, tabs and CR at both ends

// `line` split at every `separator`; n separators give n + 1 fields.
std::vector<std::string_view> Split(std::string_view line, char separator);

// `line` split at runs of spaces and tabs, empty fields dropped.
std::vector<std::string_view> SplitWhitespace(std::string_view line);

// The whole of `field` as a finite number; otherwise throws HeadMotionError at
// file:line:column saying what was expected.
double ParseFinite(std::string_view field, const std::string& file, int line, int column,
                   std::string_view expected);

// The farthest a recorded head (or marker) may lie from the lab's origin: a finite position
// beyond it is a corrupt record, not motion.
inline constexpr double kMaxPositionM = 1000;

// Throws HeadMotionError at file:line:column unless every coordinate of `p_m` lies within
// kMaxPositionM.
void CheckPosition(const Eigen::Vector3d& p_m, const std::string& file, int line, int column,
                   std::string_view what);

}  // namespace pettwin::sim::text
