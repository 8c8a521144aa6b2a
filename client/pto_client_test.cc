// The client library's channel options against two real PtoServers on loopback ports: how the
// load-balancing policy spreads one channel's calls over the addresses of its target.

#include "pto/client/pto_client.h"

#include <gtest/gtest.h>

#include <chrono>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "pto/io/scene_proto_file.h"
#include "pto/server/pto_server.h"

namespace pto::client {
namespace {

server::ServerOptions loopbackOptions() {
  server::ServerOptions o;
  o.listen = "127.0.0.1:0";
  o.workers = 1;
  o.log_level = "warn";
  return o;
}

// Two servers with separate (in-memory) scene stores, so each one's scene list shows which
// calls reached it.
class TwoServers : public ::testing::Test {
 protected:
  void SetUp() override {
    a_ = server::PtoServer::start(loopbackOptions());
    b_ = server::PtoServer::start(loopbackOptions());
    scene_ = io::loadSceneProtoFile(std::string(PTO_SOURCE_DIR) + "/scenes/corridor.json");
  }

  ConnectionOptions both(const std::string& policy) const {
    ConnectionOptions o;
    o.target = "ipv4:127.0.0.1:" + std::to_string(a_->port()) + ",127.0.0.1:" +
               std::to_string(b_->port());
    o.load_balancing = policy;
    return o;
  }

  static std::size_t sceneCount(const server::PtoServer& s) {
    ConnectionOptions o;
    o.target = "127.0.0.1:" + std::to_string(s.port());
    PtoClient direct(o);
    std::vector<pto::v1::SceneInfo> scenes;
    EXPECT_TRUE(direct.listScenes(&scenes).ok());
    return scenes.size();
  }

  // Stores `count` scenes (distinct ids) through one client, a few milliseconds apart.
  void putScenes(PtoClient& client, int count) {
    for (int i = 0; i < count; ++i) {
      pto::v1::SceneInfo info;
      ASSERT_TRUE(client.putScene("s" + std::to_string(i), scene_, &info).ok());
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }

  std::unique_ptr<server::PtoServer> a_, b_;
  pto::v1::Scene scene_;
};

TEST_F(TwoServers, RoundRobinSpreadsOneChannelsCallsOverEveryAddress) {
  PtoClient client(both("round_robin"));
  putScenes(client, 20);
  const std::size_t on_a = sceneCount(*a_), on_b = sceneCount(*b_);
  EXPECT_EQ(on_a + on_b, 20U);
  // Once both connections are up the calls alternate; the first ones may all go to the first
  // server that answered.
  EXPECT_GE(on_a, 5U);
  EXPECT_GE(on_b, 5U);
}

TEST_F(TwoServers, PickFirstKeepsEveryCallOnOneServer) {
  for (const std::string policy : {"", "pick_first"}) {
    SCOPED_TRACE("policy '" + policy + "'");
    SetUp();
    PtoClient client(both(policy));
    putScenes(client, 6);
    const std::size_t on_a = sceneCount(*a_), on_b = sceneCount(*b_);
    EXPECT_TRUE((on_a == 6U && on_b == 0U) || (on_a == 0U && on_b == 6U)) << on_a << " " << on_b;
  }
}

TEST(ConnectionOptions, AnUnknownPolicyIsAnErrorNamingIt) {
  ConnectionOptions o;
  o.load_balancing = "least_request";
  try {
    (void)makeChannel(o);
    FAIL() << "accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("load balancing: 'least_request'"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace pto::client
