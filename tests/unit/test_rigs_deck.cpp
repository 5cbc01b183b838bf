// contacts-on-deck: the histogram of contact points per collision is consistent.
#include "soydem/rigs.hpp"

#include <gtest/gtest.h>

#include <csignal>
#include <numeric>

using namespace soydem;
using namespace soydem::rigs;

TEST(RigsDeckContacts, HistogramSumsToTheCollisions) {
  RigCommon c;
  c.quick = true;
  const RigParams p = deck_contact_params(c.variety, true);
  const DeckContactResult r = run_deck_contacts(c, p, 2);
  EXPECT_EQ(r.particles, 2u);
  ASSERT_EQ(r.collisions_per_particle.size(), 2u);
  const std::size_t sum = std::accumulate(r.histogram.begin(), r.histogram.end(), std::size_t{0});
  EXPECT_EQ(sum, r.collisions);
  EXPECT_EQ(std::accumulate(r.collisions_per_particle.begin(), r.collisions_per_particle.end(), std::size_t{0}),
            r.collisions);
  EXPECT_GE(r.collisions, 2u);  // each seed lands on the deck at least once
  EXPECT_EQ(r.histogram[0], 0u);
  EXPECT_LE(r.histogram.size(), 14u);  // at most the 13 sub-spheres
}

// SIGINT/SIGTERM stop it (it ended at once on Ctrl-C, with nothing written): a pending signal
// stops it before the next seed, and the result says so and is over the seeds that finished.
TEST(RigsDeckContacts, APendingStopSignalStopsBeforeTheNextSeed) {
  RigCommon c;
  c.quick = true;
  c.handle_signals = true;
  RigParams p = deck_contact_params(c.variety, true);
  p.set_value("run-time", 0.02);
  const StopSignals outer;
  std::raise(SIGTERM);
  const DeckContactResult r = run_deck_contacts(c, p, 3);
  EXPECT_EQ(r.signal, SIGTERM);
  EXPECT_EQ(r.particles, 0u);
  EXPECT_EQ(r.requested, 3u);
  EXPECT_TRUE(r.collisions_per_particle.empty());
  EXPECT_EQ(r.collisions, 0u);
  const nlohmann::json j = r.to_json(c);
  EXPECT_EQ(j["interrupted"]["signal"], "SIGTERM");
  EXPECT_EQ(j["interrupted"]["seeds_finished"], 0);
  EXPECT_EQ(j["interrupted"]["seeds_requested"], 3);
  EXPECT_EQ(stop_signal(), SIGTERM);  // still there for the caller
}

TEST(RigsDeckContacts, NotInterruptedWithoutASignal) {
  RigCommon c;
  c.quick = true;
  RigParams p = deck_contact_params(c.variety, true);
  p.set_value("run-time", 0.02);
  const DeckContactResult r = run_deck_contacts(c, p, 1);
  EXPECT_EQ(r.signal, 0);
  EXPECT_EQ(r.particles, 1u);
  EXPECT_EQ(r.requested, 1u);
  EXPECT_TRUE(r.to_json(c)["interrupted"].is_null());
}
