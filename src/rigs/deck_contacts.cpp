// Multiple-contact analysis (docs/rig-screening.md, "contacts on the deck"): single seeds
// released above the inclined screening deck, one run per seed; every step the number of the
// seed's sub-spheres touching the deck group is recorded, a collision being a continuous
// run of steps with at least one.
#include "rigs/rig_support.hpp"
#include "soydem/factory.hpp"
#include "soydem/shapes.hpp"

#include <fmt/core.h>

#include <chrono>
#include <random>
#include <set>

namespace soydem::rigs {

using detail::num;
using detail::vec;

RigParams deck_contact_params(const std::string& variety, bool quick) {
  const RigParams s = screening_params(variety, quick);
  RigParams p;
  for (const char* k : {"incline", "aperture", "pitch-factor", "box-width", "box-length", "perforated-length",
                        "deck-thickness", "rest-speed"}) {
    for (const auto& q : s.all())
      if (q.name == k) p.add(q);
  }
  p.add({"sink-depth", 0.01, "m", "a seed this far below the deck bottom has gone through a hole", true});
  p.add({"release-x", 0.03, "m", "release point along the deck, from its upper end", true});
  p.add({"release-height", 0.01, "m", "gap between the seed's bounding sphere and the deck at release", true});
  p.add({"run-time", quick ? 0.6 : 2.0, "s", "longest run per seed", true});
  return p;
}

std::string deck_contact_config(const RigCommon& c, const RigParams& p, int index) {
  const double theta = p.get("incline");
  for (const char* k : {"aperture", "box-width", "box-length", "perforated-length", "deck-thickness", "run-time",
                        "release-height", "rest-speed", "sink-depth"})
    if (!(p.get(k) > 0)) throw Error(fmt::format("--{}: must be greater than zero", k));
  if (!(theta >= 0 && theta < 60)) throw Error(fmt::format("--incline: expected 0 to 60 deg, got {}", theta));
  // The seed is released above the deck, which runs from its upper end (x = 0) over the box and
  // the perforated section.
  const double deck_length = p.get("box-length") + p.get("perforated-length");
  const double release_x = p.get("release-x");
  if (!(release_x > 0 && release_x < deck_length))
    throw Error(fmt::format("--release-x: {:g} mm is not on the deck; expected more than 0 and less than {:g} mm "
                            "(box-length + perforated-length) from its upper end",
                            release_x * 1e3, deck_length * 1e3));
  const Quat q(Eigen::AngleAxisd(theta * kPi / 180, Vec3::UnitY()));
  const double r = detail::max_bounding_radius(c, 0.0);
  std::mt19937_64 rng(c.seed * 1000003ULL + static_cast<std::uint64_t>(index));
  const Quat orient = random_orientation(rng);
  const Vec3 pos = q * Vec3(p.get("release-x"), 0, r + p.get("release-height"));
  std::string s = fmt::format("# soydem contacts-on-deck: seed {} released on the screening deck\n", index + 1);
  s += detail::yaml_header(c, p.get("run-time"));
  s += "walls:\n";
  s += detail::deck_walls_yaml(p, 0.05);
  s += "particles:\n";
  s += fmt::format("  - template: seed\n    position: {}\n    orientation: [{}, {}, {}, {}]\n", vec(pos),
                   num(orient.w()), num(orient.x()), num(orient.y()), num(orient.z()));
  s += "outputs:\n  directory: out-contacts-on-deck\n";
  return s;
}

nlohmann::json DeckContactResult::to_json(const RigCommon& c) const {
  nlohmann::json j;
  detail::add_common_json(j, "contacts-on-deck", c);
  nlohmann::json h = nlohmann::json::object();
  nlohmann::json pct = nlohmann::json::object();
  for (std::size_t k = 1; k < histogram.size(); ++k) {
    h[std::to_string(k)] = histogram[k];
    pct[std::to_string(k)] = collisions ? 100.0 * static_cast<double>(histogram[k]) / static_cast<double>(collisions) : 0.0;
  }
  j["histogram"] = h;
  j["histogram_percent"] = pct;
  j["collisions"] = collisions;
  j["collisions_per_particle"] = collisions_per_particle;
  j["particles"] = particles;
  j["simulated_time_s"] = simulated_time_s;
  j["wall_time_s"] = wall_time_s;
  j["interrupted"] = signal == 0 ? nlohmann::json(nullptr)
                                 : nlohmann::json{{"signal", stop_signal_name(signal)},
                                                  {"seeds_finished", particles},
                                                  {"seeds_requested", requested}};
  return j;
}

DeckContactResult run_deck_contacts(const RigCommon& c, const RigParams& p, int particles) {
  if (particles < 1 || particles > 10000) throw Error("--particles: expected 1 to 10000 seeds");
  DeckContactResult res;
  res.requested = static_cast<std::size_t>(particles);
  const Quat qdeck(Eigen::AngleAxisd(p.get("incline") * kPi / 180, Vec3::UnitY()));
  const Pose deck{qdeck, Vec3::Zero()};
  const double length = p.get("box-length") + p.get("perforated-length");
  const double below = -(p.get("deck-thickness") + p.get("sink-depth"));
  const auto t0 = std::chrono::steady_clock::now();
  const StopSignals signals(c.handle_signals);
  for (int i = 0; i < particles; ++i) {
    if (const int sig = stop_signal(); sig != 0) {  // between two seeds' runs
      res.signal = sig;
      break;
    }
    Scenario sc = detail::load_rig(deck_contact_config(c, p, i), fmt::format("contacts-on-deck seed {}", i + 1));
    Simulation& sim = *sc.sim;
    int deck_group = 0;
    CollisionCounter counter;
    std::set<int> touching;
    const double v_rest = p.get("rest-speed");
    detail::WorkDir dir("");
    RunOptions ro = detail::quiet_run_options(sc, c, dir);  // a stopped seed is dropped, not resumed
    Runner runner(sc, ro);
    auto observe = [&](const Simulation& s) {
      touching.clear();
      for (const auto& wc : s.wall_contacts())
        if (wc.group == deck_group && wc.overlap > 0) touching.insert(wc.sphere);
      counter.observe(static_cast<int>(touching.size()));
    };
    auto stop = [&](const Simulation& s) -> std::string {
      if (s.step_count() % 50 != 0) return "";
      const Vec3 local = deck.to_local(s.bodies().position[0]);
      if (local.z() < below) return "through a hole";
      if (local.x() > length) return "off the end";
      if (s.time() > 0.1 && detail::at_rest(s, v_rest)) return "at rest";
      return "";
    };
    if (const RunReport rep = runner.run(stop, observe); rep.signal != 0) {
      res.signal = rep.signal;  // this seed's collisions are cut short: not counted
      break;
    }
    counter.finish();
    ++res.particles;
    res.simulated_time_s += sim.time();
    res.collisions_per_particle.push_back(counter.collisions().size());
    for (int peak : counter.collisions()) {
      if (res.histogram.size() <= static_cast<std::size_t>(peak)) res.histogram.resize(peak + 1, 0);
      ++res.histogram[peak];
      ++res.collisions;
    }
  }
  if (res.histogram.size() < 2) res.histogram.resize(2, 0);
  res.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

}  // namespace soydem::rigs
