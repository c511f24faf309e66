#include "sintonia/controller/gain_book.h"

#include <cmath>
#include <limits>
#include <stdexcept>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace sintonia::controller {
namespace {

using ::testing::HasSubstr;

LoopSpec pi_spec() {
  LoopSpec s;
  s.loop_id = "quad.roll.velocity";
  s.controller_class = ControllerClass::CTRL_PI;
  s.ts_s = 0.0041;
  s.gain_names = {"kp", "ki"};
  s.bounds = {{0.0, 1.0}, {0.0, 0.01}};
  s.u_min = -0.5;
  s.u_max = 0.5;
  return s;
}

// Snapshot of everything observable, to prove a rejection changed nothing.
struct Snapshot {
  std::uint64_t active_version;
  std::uint64_t active_hash;
  std::vector<double> active_values;
  bool has_staged;
  std::vector<double> staged_values;
  std::size_t history_size;
  bool operator==(const Snapshot&) const = default;
};
Snapshot snap(const GainBook& b) {
  return {b.active()->version, b.active()->hash, b.active()->values, b.staged().has_value(),
          b.staged() ? b.staged()->values : std::vector<double>{}, b.history().size()};
}

class GainBookTest : public ::testing::Test {
 protected:
  GainBook book_{pi_spec(), {0.1809, 0.0}};
  Candidate request(std::vector<double> v) const { return {"quad.roll.velocity", book_.active()->version, std::move(v)}; }
};

TEST_F(GainBookTest, InitialSetIsVersionOneWithItsHash) {
  const auto a = book_.active();
  EXPECT_EQ(a->version, 1u);
  EXPECT_EQ(a->loop_id, "quad.roll.velocity");
  EXPECT_EQ(a->names, (std::vector<std::string>{"kp", "ki"}));
  EXPECT_EQ(a->hash, gain_set_hash("quad.roll.velocity", ControllerClass::CTRL_PI, 1, {0.1809, 0.0}));
  EXPECT_EQ(book_.history().size(), 1u);
}

TEST_F(GainBookTest, StageThenCommitMakesTheNextVersionActive) {
  ASSERT_TRUE(book_.stage(request({0.2361, 0.001273})).ok());
  EXPECT_EQ(book_.active()->version, 1u);  // staging alone changes nothing active
  ASSERT_TRUE(book_.commit().ok());
  EXPECT_EQ(book_.active()->version, 2u);
  EXPECT_EQ(book_.active()->values, (std::vector<double>{0.2361, 0.001273}));
  EXPECT_FALSE(book_.staged().has_value());
  EXPECT_EQ(book_.history().size(), 2u);
}

TEST_F(GainBookTest, RejectionsNameTheReasonAndChangeNothing) {
  ASSERT_TRUE(book_.stage(request({0.2, 0.001})).ok());  // something staged, to see it kept
  const Snapshot before = snap(book_);
  struct Case {
    Candidate req;
    GainError code;
    const char* text;
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<Case> cases = {
      {request({nan, 0.001}), GainError::kNotFinite, "values[0] (kp) must be finite (got nan)"},
      {request({0.2, std::numeric_limits<double>::infinity()}), GainError::kNotFinite, "values[1] (ki)"},
      {request({1.5, 0.001}), GainError::kOutOfBounds, "values[0] (kp) must be in [0, 1] (got 1.5)"},
      {request({0.2, -0.001}), GainError::kOutOfBounds, "values[1] (ki) must be in [0, 0.01] (got -0.001)"},
      {{"quad.roll.angle", 1, {0.2, 0.001}}, GainError::kWrongLoopId,
       "loop_id must be 'quad.roll.velocity' (got 'quad.roll.angle')"},
      {{"quad.roll.velocity", 0, {0.2, 0.001}}, GainError::kStaleVersion,
       "expected_version must be the active version 1 of loop 'quad.roll.velocity' (got 0)"},
      {request({0.2}), GainError::kWrongLength, "values must hold 2 gains for loop 'quad.roll.velocity' (got 1)"},
      {request({0.2, 0.001, 0.0}), GainError::kWrongLength, "(got 3)"},
      {{"quad.roll.velocity", 1, {0.2, 0.001}, {"ki", "kp"}, std::nullopt}, GainError::kWrongNames,
       "names must be [kp,ki] in this order (got [ki,kp])"},
      {{"quad.roll.velocity", 1, {0.2, 0.001}, {}, ControllerClass::CTRL_PID}, GainError::kWrongStructure,
       "structure must be pi for loop 'quad.roll.velocity' (got pid)"},
  };
  for (const Case& c : cases) {
    const GainStatus v = book_.validate(c.req);
    const GainStatus s = book_.stage(c.req);
    EXPECT_EQ(v.code, c.code) << c.text;
    EXPECT_EQ(s.code, c.code) << c.text;
    EXPECT_THAT(s.message, HasSubstr(c.text));
    EXPECT_EQ(snap(book_), before) << c.text;
  }
  EXPECT_EQ(book_.staged()->values, (std::vector<double>{0.2, 0.001}));
}

TEST_F(GainBookTest, CommitWithoutStagedIsRejected) {
  const Snapshot before = snap(book_);
  const GainStatus s = book_.commit();
  EXPECT_EQ(s.code, GainError::kNothingStaged);
  EXPECT_EQ(snap(book_), before);
}

TEST_F(GainBookTest, ACommitNamingAnotherStagedSetIsRefusedAndChangesNothing) {
  ASSERT_TRUE(book_.stage(request({0.2, 0.001})).ok());
  const StagedIdentity mine = *book_.staged_identity();
  EXPECT_EQ(mine.version, 2u);
  EXPECT_EQ(mine.hash, gain_set_hash("quad.roll.velocity", ControllerClass::CTRL_PI, 2, {0.2, 0.001}));
  ASSERT_TRUE(book_.stage(request({0.07, 0.0})).ok());  // staged again, by someone else
  const Snapshot before = snap(book_);
  const GainStatus s = book_.commit(mine);
  EXPECT_EQ(s.code, GainError::kStagedMismatch);
  EXPECT_THAT(s.message, HasSubstr("staged again since"));
  EXPECT_EQ(snap(book_), before);
  ASSERT_TRUE(book_.commit(book_.staged_identity()).ok());
  EXPECT_EQ(book_.active()->values, (std::vector<double>{0.07, 0.0}));
}

TEST_F(GainBookTest, StagedSetGoesStaleWhenAnotherCommitLands) {
  ASSERT_TRUE(book_.stage(request({0.2, 0.001})).ok());
  ASSERT_TRUE(book_.rollback(1, 1).ok());  // active moves to version 2 (values of 1)
  const Snapshot before = snap(book_);
  const GainStatus s = book_.commit();
  EXPECT_EQ(s.code, GainError::kStaleVersion);
  EXPECT_THAT(s.message, HasSubstr("based on version 1 but the active version of loop 'quad.roll.velocity' is 2"));
  EXPECT_EQ(snap(book_), before);
}

TEST_F(GainBookTest, RollbackRestoresEarlierValuesAsANewVersion) {
  ASSERT_TRUE(book_.stage(request({0.2, 0.001})).ok());
  ASSERT_TRUE(book_.commit().ok());
  ASSERT_TRUE(book_.stage(request({0.3, 0.002})).ok());
  ASSERT_TRUE(book_.commit().ok());
  ASSERT_TRUE(book_.rollback(2, 3).ok());
  const auto a = book_.active();
  EXPECT_EQ(a->version, 4u);
  EXPECT_EQ(a->rollback_of, 2u);
  EXPECT_EQ(a->values, (std::vector<double>{0.2, 0.001}));
  EXPECT_EQ(a->hash, gain_set_hash(*a));
  EXPECT_NE(a->hash, book_.find(2)->hash);  // the version is part of the hash
  ASSERT_TRUE(book_.rollback(1, 4).ok());
  EXPECT_EQ(book_.active()->values, (std::vector<double>{0.1809, 0.0}));
}

TEST_F(GainBookTest, RollbackToUnknownOrFromStaleVersionIsRejected) {
  const Snapshot before = snap(book_);
  GainStatus s = book_.rollback(7, 1);
  EXPECT_EQ(s.code, GainError::kUnknownVersion);
  EXPECT_THAT(s.message, HasSubstr("target_version must be a committed version of loop 'quad.roll.velocity' in [1, 1] (got 7)"));
  s = book_.rollback(1, 5);
  EXPECT_EQ(s.code, GainError::kStaleVersion);
  EXPECT_EQ(snap(book_), before);
}

TEST_F(GainBookTest, RestoreReplacesHistoryAndRejectsCorruptSets) {
  GainBook other(pi_spec(), {0.1809, 0.0});
  ASSERT_TRUE(other.stage({"quad.roll.velocity", 1, {0.25, 0.002}}).ok());
  ASSERT_TRUE(other.commit().ok());
  std::vector<GainVersion> hist;
  for (const auto& h : other.history()) hist.push_back(*h);

  // A flipped value with the old hash is corrupt: nothing changes.
  std::vector<GainVersion> bad = hist;
  bad[1].values[0] = 0.26;
  const Snapshot before = snap(book_);
  GainStatus s = book_.restore(bad, 2);
  EXPECT_EQ(s.code, GainError::kCorrupt);
  EXPECT_THAT(s.message, HasSubstr("history[1] (version 2): hash mismatch"));
  EXPECT_EQ(snap(book_), before);
  // Unknown active version.
  s = book_.restore(hist, 9);
  EXPECT_EQ(s.code, GainError::kUnknownVersion);
  EXPECT_EQ(snap(book_), before);

  ASSERT_TRUE(book_.restore(hist, 2).ok());
  EXPECT_EQ(book_.active()->version, 2u);
  EXPECT_EQ(book_.active()->values, (std::vector<double>{0.25, 0.002}));
  EXPECT_EQ(book_.last_version(), 2u);
}

TEST(GainBook, ConstructorRejectsBadDeclarationByName) {
  LoopSpec s = pi_spec();
  s.loop_id = "bad id";
  EXPECT_THROW(GainBook(s, {0.1, 0.0}), std::invalid_argument);
  s = pi_spec();
  s.bounds = {{0.0, 1.0}};
  try {
    GainBook b(s, {0.1, 0.0});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("bounds must hold one bound per gain (2, got 1)"));
  }
  try {
    GainBook b(pi_spec(), {2.0, 0.0});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("initial values[0] (kp) must be in [0, 1] (got 2)"));
  }
}

TEST(GainSetHash, IsFnv1aOverTheCanonicalBytes) {
  // FNV-1a test vectors (Fowler/Noll/Vo reference): "" → cbf29ce484222325, "a" → af63dc4c8601ec8c.
  EXPECT_EQ(fnv1a64(""), 0xcbf29ce484222325ULL);
  EXPECT_EQ(fnv1a64("a"), 0xaf63dc4c8601ec8cULL);
  EXPECT_EQ(fnv1a64("foobar"), 0x85944171f73967e8ULL);
  // The set hash equals FNV-1a over the bytes spelled out in gain_set.h.
  std::string bytes = "L1";
  bytes.push_back('\0');
  bytes.push_back(1);  // controller_class_code(CTRL_P): the codes stored hashes were made with
  auto le = [&](std::uint64_t v) {
    for (int i = 0; i < 8; ++i) bytes.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
  };
  le(3);
  le(1);
  le(0x3ff0000000000000ULL);  // 1.0
  EXPECT_EQ(gain_set_hash("L1", ControllerClass::CTRL_P, 3, {1.0}), fnv1a64(bytes));
  EXPECT_EQ(gain_set_hash("L1", ControllerClass::CTRL_P, 3, {-0.0}), gain_set_hash("L1", ControllerClass::CTRL_P, 3, {0.0}));
  EXPECT_NE(gain_set_hash("L1", ControllerClass::CTRL_P, 3, {1.0}), gain_set_hash("L1", ControllerClass::CTRL_P, 4, {1.0}));
  // The class codes in the hashed bytes are 1..7 in the wire's order, as before the wire's enum
  // replaced the controller's own.
  EXPECT_EQ(controller_class_code(ControllerClass::CTRL_P), 1);
  EXPECT_EQ(controller_class_code(ControllerClass::CTRL_LINEAR_TF), 4);
  EXPECT_EQ(controller_class_code(ControllerClass::CTRL_FEEDBACK_GAIN), 7);
}

}  // namespace
}  // namespace sintonia::controller
