// Request/reply correlated by id over real DDS, for every vendor pairing (two participants in one
// process still talk over UDP loopback): each requester gets its own replies, and only those.
#include <gtest/gtest.h>

#include <map>
#include <mutex>
#include <thread>

#include "domain.h"
#include "sintonia/transport/request_reply.h"

namespace sintonia::transport {
namespace {

using namespace std::chrono_literals;

std::unique_ptr<Transport> start(Backend b, int domain, const std::string& partition) {
  Config c;
  c.backend = b;
  c.domain_id = domain;
  c.partition = partition;
  c.insecure = true;
  return make_transport(c);
}

void expect_correlated(Backend service_vendor, Backend client_vendor) {
  testing::DomainLease lease;
  const std::string partition = "rr-" + std::to_string(getpid());
  auto server = start(service_vendor, lease.id(), partition);
  auto client = start(client_vendor, lease.id(), partition);
  Replier<wire::GainRequest, wire::GainReply> service(*server, "test/gains", "svc", [](const wire::GainRequest& r) {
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

// The CLI's case: a fresh process calls at once, with no wait for discovery. Each call is answered,
// and carried out once however many times it was resent.
void expect_first_call_answered(Backend service_vendor, Backend client_vendor) {
  testing::DomainLease lease;
  const std::string partition = "rr-first-" + std::to_string(getpid());
  auto server = start(service_vendor, lease.id(), partition);
  std::mutex mutex;
  std::map<std::string, int> handled;
  Replier<wire::GainRequest, wire::GainReply> service(*server, "test/gains", "svc", [&](const wire::GainRequest& r) {
    std::lock_guard lock(mutex);
    ++handled[r.req.request_id];
    wire::GainReply rep;
    rep.active_version = r.expected_version + 1;
    return rep;
  });
  for (int i = 0; i < 5; ++i) {
    auto client = start(client_vendor, lease.id(), partition);
    Requester<wire::GainRequest, wire::GainReply> a(*client, "test/gains", 250ms);
    wire::GainRequest req;
    req.req.request_id = "first-" + std::to_string(i);
    req.expected_version = static_cast<std::uint64_t>(i);
    const auto reply = a.call(req, 20s);
    ASSERT_TRUE(reply) << req.req.request_id;
    EXPECT_EQ(reply->active_version, static_cast<std::uint64_t>(i + 1));
  }
  std::lock_guard lock(mutex);
  ASSERT_EQ(handled.size(), 5u);
  for (const auto& [id, n] : handled) EXPECT_EQ(n, 1) << id;
}

// A reply written before the requester's reader was matched still reaches it (kReply is
// transient-local): here the reader is created only after the reply was written.
void expect_reply_reaches_a_late_reader(Backend service_vendor, Backend client_vendor) {
  testing::DomainLease lease;
  const std::string partition = "rr-late-" + std::to_string(getpid());
  auto server = start(service_vendor, lease.id(), partition);
  auto client = start(client_vendor, lease.id(), partition);
  Writer<wire::GainReply> replies(*server, reply_topic<wire::GainReply>("test/gains"));
  wire::GainReply rep;
  rep.rep.request_id = "written-before";
  rep.active_version = 42;
  ASSERT_TRUE(replies.write(rep));
  Reader<wire::GainReply> late(*client, reply_topic<wire::GainReply>("test/gains"));
  const auto got = late.take(20s);
  ASSERT_TRUE(got);
  EXPECT_EQ(got->rep.request_id, "written-before");
  EXPECT_EQ(got->active_version, 42u);
}

TEST(RequestReplyDds, FirstCallOfAFreshRequesterFast) { expect_first_call_answered(Backend::kFast, Backend::kFast); }
TEST(RequestReplyDds, FirstCallOfAFreshRequesterCyclone) {
  expect_first_call_answered(Backend::kCyclone, Backend::kCyclone);
}
TEST(RequestReplyDds, InteropFirstCallOfAFreshRequesterFastServiceCycloneClient) {
  expect_first_call_answered(Backend::kFast, Backend::kCyclone);
}
TEST(RequestReplyDds, InteropFirstCallOfAFreshRequesterCycloneServiceFastClient) {
  expect_first_call_answered(Backend::kCyclone, Backend::kFast);
}
TEST(RequestReplyDds, ReplyReachesALateReaderFast) { expect_reply_reaches_a_late_reader(Backend::kFast, Backend::kFast); }
TEST(RequestReplyDds, ReplyReachesALateReaderCyclone) {
  expect_reply_reaches_a_late_reader(Backend::kCyclone, Backend::kCyclone);
}
TEST(RequestReplyDds, InteropReplyReachesALateReaderFastToCyclone) {
  expect_reply_reaches_a_late_reader(Backend::kFast, Backend::kCyclone);
}
TEST(RequestReplyDds, InteropReplyReachesALateReaderCycloneToFast) {
  expect_reply_reaches_a_late_reader(Backend::kCyclone, Backend::kFast);
}

TEST(RequestReplyDds, Fast) { expect_correlated(Backend::kFast, Backend::kFast); }
TEST(RequestReplyDds, Cyclone) { expect_correlated(Backend::kCyclone, Backend::kCyclone); }
TEST(RequestReplyDds, InteropFastServiceCycloneClient) { expect_correlated(Backend::kFast, Backend::kCyclone); }
TEST(RequestReplyDds, InteropCycloneServiceFastClient) { expect_correlated(Backend::kCyclone, Backend::kFast); }

}  // namespace
}  // namespace sintonia::transport
