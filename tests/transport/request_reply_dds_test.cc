// Request/reply correlated by id over real DDS, for every vendor pairing (two participants in one
// process still talk over UDP loopback): each requester gets its own replies, and only those.
#include <gtest/gtest.h>

#include <thread>

#include "domain.h"
#include "request_reply.h"

namespace sintonia::transport {
namespace {

using namespace std::chrono_literals;

std::unique_ptr<Transport> start(Backend b, int domain, const std::string& partition) {
  Config c;
  c.backend = b;
  c.domain_id = domain;
  c.partition = partition;
  return make_transport(c);
}

void expect_correlated(Backend service_vendor, Backend client_vendor) {
  testing::DomainLease lease;
  const std::string partition = "rr-" + std::to_string(getpid());
  auto server = start(service_vendor, lease.id(), partition);
  auto client = start(client_vendor, lease.id(), partition);
  Replier<wire::GainRequest, wire::GainReply> service(*server, "test/gains", [](const wire::GainRequest& r) {
    wire::GainReply rep;
    rep.asset_id = r.asset_id;
    rep.active_version = r.expected_version * 10;
    return rep;
  });
  Requester<wire::GainRequest, wire::GainReply> a(*client, "test/gains"), b(*client, "test/gains");
  ASSERT_TRUE(a.wait_for_service(20s));
  ASSERT_TRUE(b.wait_for_service(20s));
  std::this_thread::sleep_for(1s);  // cross-vendor matching settles after the first match
  std::vector<std::thread> callers;
  std::atomic<int> good{0};
  for (int t = 0; t < 2; ++t) {
    callers.emplace_back([&, t] {
      auto& requester = t == 0 ? a : b;
      for (int i = 1; i <= 50; ++i) {
        wire::GainRequest req;
        req.req.request_id = "r" + std::to_string(t) + "-" + std::to_string(i);
        req.asset_id = "quad-" + std::to_string(t);
        req.expected_version = static_cast<std::uint64_t>(100 * t + i);
        auto rep = requester.call(req, 5s);
        if (rep && rep->rep.request_id == req.req.request_id && rep->asset_id == req.asset_id &&
            rep->active_version == req.expected_version * 10) {
          ++good;
        }
      }
    });
  }
  for (auto& c : callers) c.join();
  EXPECT_EQ(good.load(), 100);
}

TEST(RequestReplyDds, Fast) { expect_correlated(Backend::kFast, Backend::kFast); }
TEST(RequestReplyDds, Cyclone) { expect_correlated(Backend::kCyclone, Backend::kCyclone); }
TEST(RequestReplyDds, InteropFastServiceCycloneClient) { expect_correlated(Backend::kFast, Backend::kCyclone); }
TEST(RequestReplyDds, InteropCycloneServiceFastClient) { expect_correlated(Backend::kCyclone, Backend::kFast); }

}  // namespace
}  // namespace sintonia::transport
