// The transport contract, on the in-process backend: what every backend must do.
#include <gtest/gtest.h>

#include <atomic>
#include <map>
#include <mutex>

#include "sintonia/transport/inproc_transport.h"
#include "sintonia/transport/request_reply.h"
#include "sintonia/transport/sender.h"
#include "sintonia/transport/typed.h"

namespace sintonia::transport {
namespace {

using namespace std::chrono_literals;

std::unique_ptr<Transport> bus(const std::string& partition, int domain = 1) {
  Config c;
  c.backend = Backend::kInproc;
  c.domain_id = domain;
  c.partition = partition;
  return make_inproc_transport(c);
}

wire::LoopSample sample(std::uint64_t seq) {
  wire::LoopSample s;
  s.asset_id = "quad-1";
  s.loop_id = "rate";
  s.seq = seq;
  s.measurement = 0.5 * static_cast<double>(seq);
  return s;
}

TEST(TransportContract, ReaderReceivesEverySampleInOrder) {
  auto t = bus("order");
  Reader<wire::LoopSample> r(*t, topic<wire::LoopSample>("loop/samples", QosClass::kStreamReliable));
  Writer<wire::LoopSample> w(*t, topic<wire::LoopSample>("loop/samples", QosClass::kStreamReliable));
  for (std::uint64_t i = 1; i <= 100; ++i) ASSERT_TRUE(w.write(sample(i)));
  auto got = r.take_all();
  ASSERT_EQ(got.size(), 100u);
  for (std::uint64_t i = 1; i <= 100; ++i) EXPECT_EQ(got[i - 1], sample(i));
}

TEST(TransportContract, MatchCountsFollowEndpoints) {
  auto t = bus("match");
  Writer<wire::LoopSample> w(*t, topic<wire::LoopSample>("m", QosClass::kStreamReliable));
  EXPECT_EQ(w.matched_readers(), 0);
  {
    Reader<wire::LoopSample> r(*t, topic<wire::LoopSample>("m", QosClass::kStreamReliable));
    EXPECT_EQ(w.matched_readers(), 1);
    EXPECT_EQ(r.matched_writers(), 1);
  }
  EXPECT_EQ(w.matched_readers(), 0);
}

TEST(TransportContract, PartitionsAndDomainsIsolate) {
  auto a = bus("pa"), b = bus("pb"), c = bus("pa", 2);
  Reader<wire::LoopSample> rb(*b, topic<wire::LoopSample>("iso", QosClass::kStreamReliable));
  Reader<wire::LoopSample> rc(*c, topic<wire::LoopSample>("iso", QosClass::kStreamReliable));
  Writer<wire::LoopSample> wa(*a, topic<wire::LoopSample>("iso", QosClass::kStreamReliable));
  wa.write(sample(1));
  EXPECT_FALSE(rb.take());
  EXPECT_FALSE(rc.take());
}

TEST(TransportContract, StateLateJoinerGetsOnlyTheLastSamplePerKey) {
  auto t = bus("state");
  Writer<wire::LoopSample> w(*t, topic<wire::LoopSample>("state", QosClass::kState));
  for (std::uint64_t i = 1; i <= 5; ++i) w.write(sample(i));
  auto other = sample(9);
  other.loop_id = "angle";
  w.write(other);
  Reader<wire::LoopSample> late(*t, topic<wire::LoopSample>("state", QosClass::kState));
  auto got = late.take_all();
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0], other);      // keys in order: "quad-1\x1f" "angle" < "rate"
  EXPECT_EQ(got[1], sample(5));
}

TEST(TransportContract, StreamLateJoinerGetsNothingOld) {
  auto t = bus("stream");
  Writer<wire::LoopSample> w(*t, topic<wire::LoopSample>("s", QosClass::kStreamReliable));
  w.write(sample(1));
  Reader<wire::LoopSample> late(*t, topic<wire::LoopSample>("s", QosClass::kStreamReliable));
  EXPECT_FALSE(late.take());
}

TEST(TransportContract, QosMismatchOnATopicIsRejected) {
  auto t = bus("qos");
  Writer<wire::LoopSample> w(*t, topic<wire::LoopSample>("q", QosClass::kState));
  EXPECT_THROW(Reader<wire::LoopSample>(*t, topic<wire::LoopSample>("q", QosClass::kStreamBestEffort)), TransportError);
}

TEST(TransportContract, ReaderWaitTimesOutWithoutData) {
  auto t = bus("wait");
  Reader<wire::LoopSample> r(*t, topic<wire::LoopSample>("w", QosClass::kStreamReliable));
  const auto start = std::chrono::steady_clock::now();
  EXPECT_FALSE(r.take(30ms));
  EXPECT_GE(std::chrono::steady_clock::now() - start, 30ms);
}

TEST(TransportContract, NoCallbackAfterTheSubscriptionIsGone) {
  auto t = bus("gone");
  std::atomic<int> calls{0};
  Writer<wire::LoopSample> w(*t, topic<wire::LoopSample>("g", QosClass::kStreamReliable));
  {
    Subscription<wire::LoopSample> s(*t, topic<wire::LoopSample>("g", QosClass::kStreamReliable),
                                     [&](const wire::LoopSample&) { ++calls; });
    w.write(sample(1));
  }
  w.write(sample(2));
  EXPECT_EQ(calls.load(), 1);
}

wire::GainReply answer(const wire::GainRequest& req) {
  wire::GainReply rep;
  rep.asset_id = req.asset_id;
  rep.loop_id = req.loop_id;
  rep.active_version = req.expected_version + 1;
  return rep;
}

TEST(TransportContract, RequestReplyIsCorrelatedById) {
  auto t = bus("rr");
  Replier<wire::GainRequest, wire::GainReply> service(*t, "gains", "svc", answer);
  Requester<wire::GainRequest, wire::GainReply> a(*t, "gains"), b(*t, "gains");
  ASSERT_TRUE(a.wait_for_service(100ms));
  wire::GainRequest req;
  req.req.request_id = "req-a";
  req.asset_id = "quad-1";
  req.expected_version = 6;
  auto reply = a.call(req, 1s);
  ASSERT_TRUE(reply);
  EXPECT_EQ(reply->rep.request_id, "req-a");
  EXPECT_EQ(reply->active_version, 7u);
  req.req.request_id = "req-b";
  req.expected_version = 1;
  auto reply_b = b.call(req, 1s);
  ASSERT_TRUE(reply_b);
  EXPECT_EQ(reply_b->rep.request_id, "req-b");
  EXPECT_EQ(reply_b->active_version, 2u);
}

// Two controllers (one per vehicle) serve the same service; the one that does not host the asset
// answers NOT_FOUND, first. The requester hears the one that does; a NOT_FOUND from both is the answer.
TEST(TransportContract, ANotFoundFromOneResponderDoesNotHideTheOneThatHoldsIt) {
  auto t = bus("rr-two");
  const auto serving = [](const std::string& asset) {
    return [asset](const wire::GainRequest& req) {
      wire::GainReply rep;
      if (req.asset_id != asset) {
        rep.rep.status = wire::ReplyStatus::STATUS_NOT_FOUND;
        rep.rep.reason = "not hosted here";
        return rep;
      }
      std::this_thread::sleep_for(50ms);  // the host answers after the other one
      rep.asset_id = asset;
      return rep;
    };
  };
  Replier<wire::GainRequest, wire::GainReply> v1(*t, "gains", "controller-v1", serving("quad-1"));
  Replier<wire::GainRequest, wire::GainReply> v2(*t, "gains", "controller-v2", serving("quad-2"));
  Requester<wire::GainRequest, wire::GainReply> client(*t, "gains");
  ASSERT_TRUE(wait_until([&] { return client.responders() == 2; }, 1s));
  wire::GainRequest req;
  req.req.request_id = "for-quad-2";
  req.asset_id = "quad-2";
  auto reply = client.call(req, 2s);
  ASSERT_TRUE(reply);
  EXPECT_EQ(reply->rep.status, wire::ReplyStatus::STATUS_OK);
  EXPECT_EQ(reply->rep.responder, "controller-v2");
  req.req.request_id = "for-nobody";
  req.asset_id = "quad-9";
  const auto asked = std::chrono::steady_clock::now();
  reply = client.call(req, 5s);
  ASSERT_TRUE(reply);
  EXPECT_EQ(reply->rep.status, wire::ReplyStatus::STATUS_NOT_FOUND);
  EXPECT_LT(std::chrono::steady_clock::now() - asked, 1s);  // both said so: no need to wait for the timeout
}

// The requester a service sees is the identity of the transport that wrote the request, whatever
// the request says (DDS backends: the sender partition, proven by DDS Security; sender.h).
TEST(TransportContract, AServiceSeesTheSendersIdentityNotTheRequestsWord) {
  Config c;
  c.backend = Backend::kInproc;
  c.partition = "rr-identity";
  c.identity = "controller";
  auto service_side = make_inproc_transport(c);
  c.identity = "operator-bob";
  auto bob = make_inproc_transport(c);
  Replier<wire::GainRequest, wire::GainReply> service(*service_side, "gains", "svc", [](const wire::GainRequest& r) {
    wire::GainReply rep;
    rep.rep.reason = "seen as " + r.req.requester;
    return rep;
  });
  Requester<wire::GainRequest, wire::GainReply> client(*bob, "gains");
  wire::GainRequest req;
  req.req.request_id = "req-spoof";
  req.req.requester = "tuner";
  const auto reply = client.call(req, 1s);
  ASSERT_TRUE(reply);
  EXPECT_EQ(reply->rep.reason, "seen as operator-bob");
}

TEST(SenderPartition, NamesAndPartitionsThatProveASender) {
  EXPECT_TRUE(valid_identity("tuner"));
  EXPECT_TRUE(valid_identity("operator-alice"));
  EXPECT_TRUE(valid_identity("observer-2"));
  EXPECT_TRUE(valid_identity(std::string(kMaxIdentityLength, 'a')));
  for (const char* bad : {"", "op.alice", "Operator", "op--alice", "-op", "op-", "2op", "op alice", "op*", "op/x"})
    EXPECT_FALSE(valid_identity(bad)) << bad;
  EXPECT_FALSE(valid_identity(std::string(kMaxIdentityLength + 1, 'a')));

  EXPECT_EQ(sender_partition("sintonia", "operator-alice"), "sintonia.from.operator-alice");
  EXPECT_EQ(senders_partition("sintonia"), "sintonia.from.*");
  EXPECT_EQ(sender_of("sintonia", "sintonia.from.operator-alice"), "operator-alice");
  // What a writer could try with permissions for "*.from.alice": nothing names anyone else.
  EXPECT_EQ(sender_of("sintonia", "sintonia.from.bob.from.alice"), std::nullopt);
  EXPECT_EQ(sender_of("sintonia", "other.from.alice"), std::nullopt);
  EXPECT_EQ(sender_of("sintonia", "sintonia.from.*"), std::nullopt);
  EXPECT_EQ(sender_of("sintonia", "sintonia.from."), std::nullopt);
  EXPECT_EQ(sender_of("sintonia", "sintonia"), std::nullopt);
  EXPECT_EQ(sender_of("s", "sintonia.from.alice"), std::nullopt);
}

TEST(TransportContract, AResentRequestIdIsAnsweredAgainWithoutBeingCarriedOutTwice) {
  auto t = bus("rr-dup");
  std::atomic<int> handled{0};
  Replier<wire::GainRequest, wire::GainReply> service(*t, "gains", "svc", [&](const wire::GainRequest& r) {
    ++handled;
    return answer(r);
  });
  std::mutex mutex;
  std::vector<wire::GainReply> replies;
  Subscription<wire::GainReply> watch(*t, reply_topic<wire::GainReply>("gains"), [&](const wire::GainReply& r) {
    std::lock_guard lock(mutex);
    replies.push_back(r);
  });
  const auto count = [&] {
    std::lock_guard lock(mutex);
    return replies.size();
  };
  Writer<wire::GainRequest> raw(*t, request_topic<wire::GainRequest>("gains"));
  wire::GainRequest req;
  req.req.request_id = "commit-1";
  req.expected_version = 3;
  ASSERT_TRUE(raw.write(req));
  ASSERT_TRUE(wait_until([&] { return count() == 1; }, 1s));
  req.expected_version = 8;  // same id: the service must not look at it again
  ASSERT_TRUE(raw.write(req));
  ASSERT_TRUE(wait_until([&] { return count() == 2; }, 1s));
  EXPECT_EQ(handled.load(), 1);
  for (const auto& r : replies) {
    EXPECT_EQ(r.rep.request_id, "commit-1");
    EXPECT_EQ(r.active_version, 4u);
  }
  req.req.request_id = "commit-2";
  ASSERT_TRUE(raw.write(req));
  ASSERT_TRUE(wait_until([&] { return count() == 3; }, 1s));
  EXPECT_EQ(handled.load(), 2);
  EXPECT_EQ(replies.back().active_version, 9u);
}

// A burst larger than the admission queue: every request gets an answer at once, either its own
// (in arrival order) or OVERLOADED with nothing done; a resend of a request still waiting is not
// queued twice, and an OVERLOADED request resent later is served.
TEST(TransportContract, ABurstPastTheAdmissionQueueIsAnsweredOverloadedNotDropped) {
  auto t = bus("rr-burst");
  std::mutex gate;
  std::unique_lock hold(gate);  // the service is stuck on its first request until released
  std::atomic<int> handled{0}, entered{0};
  Replier<wire::GainRequest, wire::GainReply> service(*t, "gains", "svc", [&](const wire::GainRequest& r) {
    ++entered;
    std::lock_guard wait(gate);
    ++handled;
    return answer(r);
  }, 4);
  std::mutex mutex;
  std::map<std::string, std::vector<wire::ReplyStatus>> replies;
  Subscription<wire::GainReply> watch(*t, reply_topic<wire::GainReply>("gains"), [&](const wire::GainReply& r) {
    std::lock_guard lock(mutex);
    replies[r.rep.request_id].push_back(r.rep.status);
  });
  Writer<wire::GainRequest> raw(*t, request_topic<wire::GainRequest>("gains"));
  wire::GainRequest req;
  for (int i = 0; i < 20; ++i) {
    req.req.request_id = "r" + std::to_string(i);
    ASSERT_TRUE(raw.write(req));
    if (i == 0) {
      ASSERT_TRUE(wait_until([&] { return entered == 1; }, 1s));  // r0 is being handled
    }
  }
  req.req.request_id = "r2";  // waiting: not queued twice
  ASSERT_TRUE(raw.write(req));
  // r0 is being handled, r1..r4 wait (capacity 4), r5..r19 are refused at once.
  ASSERT_TRUE(wait_until([&] { return service.overloaded() >= 15; }, 1s));
  {
    std::lock_guard lock(mutex);
    for (int i = 5; i < 20; ++i)
      EXPECT_EQ(replies["r" + std::to_string(i)], std::vector<wire::ReplyStatus>{wire::ReplyStatus::STATUS_OVERLOADED}) << i;
  }
  EXPECT_EQ(service.overloaded(), 15u);
  hold.unlock();
  ASSERT_TRUE(wait_until([&] { return handled == 5; }, 1s));
  req.req.request_id = "r7";  // resent after its OVERLOADED: now there is room
  ASSERT_TRUE(raw.write(req));
  ASSERT_TRUE(wait_until([&] { return handled == 6; }, 1s));
  std::lock_guard lock(mutex);
  for (int i = 0; i < 5; ++i)
    EXPECT_EQ(replies["r" + std::to_string(i)], std::vector<wire::ReplyStatus>{wire::ReplyStatus::STATUS_OK}) << i;
  EXPECT_EQ(replies["r7"].back(), wire::ReplyStatus::STATUS_OK);
  EXPECT_EQ(handled.load(), 6);
}

// A requester resends after OVERLOADED until it is served.
TEST(TransportContract, ARequesterResendsAfterOverloadedUntilServed) {
  auto t = bus("rr-overload");
  std::atomic<int> refusals{0};
  Writer<wire::GainReply> replies(*t, reply_topic<wire::GainReply>("gains"));
  Subscription<wire::GainRequest> service(*t, request_topic<wire::GainRequest>("gains"), [&](const wire::GainRequest& r) {
    wire::GainReply rep = answer(r);
    rep.rep.request_id = r.req.request_id;
    if (refusals++ < 2) rep.rep.status = wire::ReplyStatus::STATUS_OVERLOADED;
    replies.write(rep);
  });
  Requester<wire::GainRequest, wire::GainReply> a(*t, "gains", 10ms);
  wire::GainRequest req;
  req.req.request_id = "busy-1";
  req.expected_version = 1;
  const auto reply = a.call(req, 2s);
  ASSERT_TRUE(reply);
  EXPECT_EQ(reply->rep.status, wire::ReplyStatus::STATUS_OK);
  EXPECT_EQ(refusals.load(), 3);
}

TEST(TransportContract, ARequestWithoutReplyIsResentWithTheSameIdUntilAnswered) {
  auto t = bus("rr-resend");
  // A service that drops the first two copies, as a reader not yet matched would.
  std::vector<std::string> seen;
  Writer<wire::GainReply> replies(*t, reply_topic<wire::GainReply>("gains"));
  Subscription<wire::GainRequest> service(*t, request_topic<wire::GainRequest>("gains"),
                                          [&](const wire::GainRequest& r) {
                                            seen.push_back(r.req.request_id);
                                            if (seen.size() < 3) return;
                                            wire::GainReply rep = answer(r);
                                            rep.rep.request_id = r.req.request_id;
                                            replies.write(rep);
                                          });
  Requester<wire::GainRequest, wire::GainReply> a(*t, "gains", 20ms);
  wire::GainRequest req;
  req.req.request_id = "late-1";
  req.expected_version = 1;
  const auto reply = a.call(req, 2s);
  ASSERT_TRUE(reply);
  EXPECT_EQ(reply->active_version, 2u);
  EXPECT_EQ(seen, (std::vector<std::string>{"late-1", "late-1", "late-1"}));
}

TEST(TransportContract, KeyLongerThan255BytesIsRejectedWithAReason) {
  auto t = bus("longkey");
  Writer<wire::LoopSample> w(*t, topic<wire::LoopSample>("k", QosClass::kState));
  auto s = sample(1);
  s.asset_id.assign(255, 'a');
  EXPECT_TRUE(w.write(s));
  s.asset_id.assign(256, 'a');
  try {
    w.write(s);
    ADD_FAILURE() << "a 256-byte key was accepted";
  } catch (const TransportError& e) {
    EXPECT_STREQ(e.what(), "topic 'k': key strings are limited to 255 bytes");
  }
}

TEST(TransportContract, RequestWithoutServiceTimesOut) {
  auto t = bus("rr-none");
  Requester<wire::GainRequest, wire::GainReply> a(*t, "nobody");
  wire::GainRequest req;
  req.req.request_id = "lonely";
  EXPECT_FALSE(a.call(req, 20ms));
}

}  // namespace
}  // namespace sintonia::transport
