// dds::HandshakeStuck: when an agent decides that its DDS Security handshake with the pose
// source will not finish on its own (and rejoins with a fresh participant); dds::DiscoveredFor:
// when it has known the supervisor long enough that a missing assignment is a stuck delivery.
#include <gtest/gtest.h>

#include <vector>

#include "convoy/dds/participant.hpp"

namespace convoy::dds {
namespace {

PeerState Peer(const char* name, double known_for_s, bool authenticated = false,
               bool refused = false) {
  PeerState peer;
  peer.name = name;
  peer.known_for_s = known_for_s;
  peer.authenticated = authenticated;
  peer.refused = refused;
  return peer;
}

TEST(DdsPeers, AHandshakePendingPastTheLimitIsStuck) {
  EXPECT_TRUE(HandshakeStuck({Peer("convoy-plant", 3.5)}, "convoy-plant", 3.0));
  EXPECT_TRUE(HandshakeStuck({Peer("convoy-supervisor", 9.0, true), Peer("convoy-plant", 3.0)},
                             "convoy-plant", 3.0));
}

TEST(DdsPeers, PendingForLessThanTheLimitIsNotStuckYet) {
  EXPECT_FALSE(HandshakeStuck({Peer("convoy-plant", 2.9)}, "convoy-plant", 3.0));
}

TEST(DdsPeers, NobodyOfThatNameIsNotStuck) {
  // The pose source has not started: nothing to repair by rejoining.
  EXPECT_FALSE(HandshakeStuck({}, "convoy-plant", 3.0));
  EXPECT_FALSE(HandshakeStuck({Peer("convoy-supervisor", 30.0)}, "convoy-plant", 3.0));
}

TEST(DdsPeers, ARefusedPeerIsNotStuck) {
  // A plain participant, or one of another CA, that calls itself convoy-plant: its handshake
  // failed, which a rejoin would not change (and an intruder must not make agents rejoin).
  EXPECT_FALSE(HandshakeStuck({Peer("convoy-plant", 30.0, false, true)}, "convoy-plant", 3.0));
}

TEST(DdsPeers, OneAuthenticatedPeerOfThatNameIsEnough) {
  EXPECT_FALSE(HandshakeStuck({Peer("convoy-plant", 30.0), Peer("convoy-plant", 30.0, true)},
                              "convoy-plant", 3.0));
  EXPECT_FALSE(HandshakeStuck({Peer("convoy-plant", 30.0, true), Peer("convoy-plant", 30.0)},
                              "convoy-plant", 3.0));
}

TEST(DdsPeers, DiscoveredForCountsOnlyPeersOfThatNameKnownLongEnough) {
  EXPECT_TRUE(DiscoveredFor({Peer("convoy-supervisor", 3.0)}, "convoy-supervisor", 3.0, false));
  EXPECT_FALSE(DiscoveredFor({Peer("convoy-supervisor", 2.9)}, "convoy-supervisor", 3.0, false));
  EXPECT_FALSE(DiscoveredFor({Peer("convoy-plant", 30.0)}, "convoy-supervisor", 3.0, false));
  EXPECT_FALSE(DiscoveredFor({}, "convoy-supervisor", 3.0, false));
  EXPECT_TRUE(DiscoveredFor({Peer("convoy-plant", 9.0), Peer("convoy-supervisor", 4.0)},
                            "convoy-supervisor", 3.0, false));
}

TEST(DdsPeers, DiscoveredForIgnoresRefusedAndSecuredUnauthenticatedPeers) {
  // An intruder calling itself convoy-supervisor must not make a secured agent rejoin.
  EXPECT_FALSE(DiscoveredFor({Peer("convoy-supervisor", 30.0, false, true)}, "convoy-supervisor",
                             3.0, false));
  EXPECT_FALSE(DiscoveredFor({Peer("convoy-supervisor", 30.0)}, "convoy-supervisor", 3.0, true));
  EXPECT_TRUE(
      DiscoveredFor({Peer("convoy-supervisor", 30.0, true)}, "convoy-supervisor", 3.0, true));
}

}  // namespace
}  // namespace convoy::dds
