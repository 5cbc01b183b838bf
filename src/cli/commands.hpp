// Sub-commands register themselves here, one source file each (cmd_*.cpp), so adding a
// command touches no other file. main.cpp sorts them by key and adds them to the App.
#pragma once

#include <CLI/CLI.hpp>
#include <fmt/core.h>

#include <charconv>
#include <cmath>
#include <cstdint>
#include <functional>
#include <string>
#include <utility>
#include <vector>

namespace soydem::cli {

// A setup function adds one sub-command to the app (with its options and callback).
// Callbacks report user errors by throwing soydem::Error.
using CommandSetup = std::function<void(CLI::App& app)>;

struct CommandRegistrar {
  CommandRegistrar(std::string sort_key, CommandSetup setup);
};

std::vector<std::pair<std::string, CommandSetup>>& command_registry();

// Option checks with short messages (CLI11's own print bounds such as 1.8e308 in full). The
// text is parsed as a number; CLI11 converts it again afterwards.
namespace detail {
inline bool parse_number(const std::string& text, double& v) {
  const char* end = text.data() + text.size();
  const auto [p, ec] = std::from_chars(text.data(), end, v);
  return ec == std::errc() && p == end;
}

// A finite number for which `ok` holds; otherwise "expected <expected>, got '<text>'".
template <class Ok>
CLI::Validator finite_number(Ok ok, std::string expected, std::string description) {
  return CLI::Validator(
      [ok, expected](std::string& s) -> std::string {
        double v = 0;
        if (!parse_number(s, v) || !std::isfinite(v) || !ok(v)) return "expected " + expected + ", got '" + s + "'";
        return {};
      },
      std::move(description));
}
}  // namespace detail

// A finite number > 0.
inline CLI::Validator positive_number() {
  return detail::finite_number([](double v) { return v > 0; }, "a number greater than 0", "NUMBER > 0");
}

// A finite number >= 0.
inline CLI::Validator non_negative_number() {
  return detail::finite_number([](double v) { return v >= 0; }, "a number of at least 0", "NUMBER >= 0");
}

// A finite number in [lo, hi] (NaN is refused, unlike with CLI::Range).
inline CLI::Validator number_in_range(double lo, double hi) {
  return detail::finite_number([lo, hi](double v) { return v >= lo && v <= hi; },
                               fmt::format("a number from {:g} to {:g}", lo, hi),
                               fmt::format("NUMBER in [{:g}, {:g}]", lo, hi));
}

// A file or folder name that is not empty: an empty one was taken for the option not given, and
// `--export-config ''` ran the whole rig, `--out ''` wrote no results, `--png ''` drew nothing.
inline CLI::Validator non_empty_path() {
  return CLI::Validator(
      [](std::string& s) -> std::string { return s.empty() ? "expected a file or folder name, got ''" : std::string(); },
      "PATH");
}

// A random seed: an integer 0 .. 2^62 (what a scenario's simulation.seed accepts).
inline constexpr std::uint64_t kMaxSeed = std::uint64_t(1) << 62;
inline CLI::Validator seed_number() {
  return CLI::Validator(
      [](std::string& s) -> std::string {
        std::uint64_t v = 0;
        const char* end = s.data() + s.size();
        const auto [p, ec] = std::from_chars(s.data(), end, v);
        if (s.empty() || s[0] == '-' || ec != std::errc() || p != end || v > kMaxSeed)
          return "expected an integer from 0 to 2^62 (4611686018427387904), got '" + s + "'";
        return {};
      },
      "0..2^62");
}

}  // namespace soydem::cli
