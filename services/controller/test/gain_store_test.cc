#include "sintonia/controller/gain_store.h"

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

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
  s.gain_names = {"rho", "varrho"};
  s.bounds = {{-1.0, 1.0}, {-1.0, 1.0}};
  return s;
}

std::string read(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}
void write(const std::filesystem::path& p, const std::string& s) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out << s;
}

class GainStoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("sintonia_gain_store_test_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  GainBook book_with_history() {
    GainBook b(pi_spec(), {0.1809, 0.0});
    // Values that do not print exactly in decimal, to prove the exact round trip.
    EXPECT_TRUE(b.stage({"quad.roll.velocity", 1, {0.2361, 0.001273}}).ok());
    EXPECT_TRUE(b.commit().ok());
    EXPECT_TRUE(b.stage({"quad.roll.velocity", 2, {0.1 + 0.2, -1e-300}}).ok());
    EXPECT_TRUE(b.commit().ok());
    EXPECT_TRUE(b.rollback(2, 3).ok());
    return b;
  }

  std::filesystem::path dir_;
};

TEST_F(GainStoreTest, RoundTripIsExact) {
  GainStore store(dir_);
  GainBook b = book_with_history();
  store.save(b);
  const auto h = store.load("quad.roll.velocity");
  ASSERT_TRUE(h.has_value());
  EXPECT_EQ(h->active_version, 4u);
  ASSERT_EQ(h->sets.size(), 4u);
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(h->sets[i].values, b.history()[i]->values) << i;  // bit-exact
    EXPECT_EQ(h->sets[i].hash, b.history()[i]->hash) << i;
    EXPECT_EQ(h->sets[i].version, b.history()[i]->version) << i;
    EXPECT_EQ(h->sets[i].rollback_of, b.history()[i]->rollback_of) << i;
    EXPECT_EQ(h->sets[i].names, b.history()[i]->names) << i;
  }
  EXPECT_EQ(h->sets[2].values[0], 0.1 + 0.2);

  GainBook fresh(pi_spec(), {0.0, 0.0});
  ASSERT_TRUE(store.restore(fresh));
  EXPECT_EQ(fresh.active()->version, 4u);
  EXPECT_EQ(fresh.active()->values, b.active()->values);
  EXPECT_EQ(fresh.last_version(), 4u);
  EXPECT_FALSE(fresh.staged().has_value());
}

TEST_F(GainStoreTest, AnsweredRequestsRoundTripAndMalformedOnesAreRefusedByLine) {
  GainStore store(dir_);
  GainHistory h = history_of(book_with_history());
  h.answered = {{"tuner-1-2", 2}, {"op-3", 4}};
  store.save(h);
  GainBook fresh(pi_spec(), {0.0, 0.0});
  std::vector<AnsweredRequest> answered;
  ASSERT_TRUE(store.restore(fresh, &answered));
  EXPECT_EQ(answered, h.answered);
  for (const char* bad : {"request tuner-1\n", "request a b\n", "request  5\n"}) {
    std::string text = encode_history(history_of(book_with_history()));
    text = text.substr(0, text.rfind("checksum "));
    text += bad;
    text += "checksum " + [&] {
      char b[17];
      std::snprintf(b, sizeof b, "%016llx", static_cast<unsigned long long>(fnv1a64(text)));
      return std::string(b);
    }() + "\n";
    try {
      decode_history(text, "f.gains");
      ADD_FAILURE() << "accepted " << bad;
    } catch (const StoreError& e) {
      EXPECT_THAT(e.what(), HasSubstr("expected 'request <request id> <version>'")) << bad;
    }
  }
  EXPECT_FALSE(storable_token(""));
  EXPECT_FALSE(storable_token(std::string(kMaxRequestIdBytes + 1, 'a')));
  EXPECT_FALSE(storable_token("a\tb"));
  EXPECT_TRUE(storable_token(std::string(kMaxRequestIdBytes, 'a')));
}

// The audit trail: who committed each version survives the file, and a misplaced `by` is refused.
TEST_F(GainStoreTest, CommittersRoundTripAndMisplacedOnesAreRefusedByLine) {
  GainBook b(pi_spec(), {0.1809, 0.0});
  ASSERT_TRUE(b.stage({"quad.roll.velocity", 1, {0.2361, 0.001273}}).ok());
  ASSERT_TRUE(b.commit(std::nullopt, "tuner").ok());
  ASSERT_TRUE(b.rollback(1, 2, "operator-alice").ok());
  const std::string text = encode_history(history_of(b));
  EXPECT_THAT(text, HasSubstr("\nby 2 tuner\nset 3 1 "));
  EXPECT_THAT(text, HasSubstr("\nby 3 operator-alice\n"));
  const GainHistory h = decode_history(text, "f.gains");
  ASSERT_EQ(h.sets.size(), 3u);
  EXPECT_EQ(h.sets[0].committed_by, "");
  EXPECT_EQ(h.sets[1].committed_by, "tuner");
  EXPECT_EQ(h.sets[2].committed_by, "operator-alice");
  EXPECT_EQ(h.sets[1].hash, b.history()[1]->hash);  // not part of the hash
  const auto resigned = [](std::string t) {
    t = t.substr(0, t.rfind("checksum "));
    char sum[17];
    std::snprintf(sum, sizeof sum, "%016llx", static_cast<unsigned long long>(fnv1a64(t)));
    return t + "checksum " + sum + "\n";
  };
  const std::string body = text.substr(0, text.rfind("checksum "));
  const std::vector<std::pair<std::string, std::string>> cases{
      {"by 2 someone\n", "'by 2' must follow the set line of version 2, once"},  // not after its set
      {"by 3 again\n", "'by 3' must follow the set line of version 3, once"},    // twice
      {"by 3\n", "expected 'by <version> <identity>'"},
  };
  for (const auto& [line, message] : cases) {
    try {
      decode_history(resigned(body + line), "f.gains");
      ADD_FAILURE() << "accepted " << line;
    } catch (const StoreError& e) {
      EXPECT_THAT(e.what(), HasSubstr(message)) << line;
    }
  }
}

TEST_F(GainStoreTest, SaveLeavesNoTemporaryFileAndReplacesTheOldOne) {
  GainStore store(dir_);
  GainBook b(pi_spec(), {0.1809, 0.0});
  store.save(b);
  ASSERT_TRUE(b.stage({"quad.roll.velocity", 1, {0.2, 0.001}}).ok());
  ASSERT_TRUE(b.commit().ok());
  store.save(b);
  std::vector<std::string> names;
  for (const auto& e : std::filesystem::directory_iterator(dir_)) names.push_back(e.path().filename().string());
  EXPECT_EQ(names, (std::vector<std::string>{"quad.roll.velocity.gains"}));
  EXPECT_EQ(store.load("quad.roll.velocity")->active_version, 2u);
}

TEST_F(GainStoreTest, MissingFileIsNoHistory) {
  GainStore store(dir_);
  EXPECT_FALSE(store.load("quad.roll.velocity").has_value());
  GainBook b(pi_spec(), {0.1809, 0.0});
  EXPECT_FALSE(store.restore(b));
  EXPECT_EQ(b.active()->version, 1u);
}

TEST_F(GainStoreTest, CorruptFileIsRejectedNamingTheFileAndChangesNothing) {
  GainStore store(dir_);
  store.save(book_with_history());
  const auto file = store.path_for("quad.roll.velocity");
  const std::string good = read(file);

  GainBook b(pi_spec(), {0.1809, 0.0});
  ASSERT_TRUE(b.stage({"quad.roll.velocity", 1, {0.2, 0.001}}).ok());
  const auto expect_rejected = [&](const std::string& text, const std::string& why) {
    write(file, text);
    try {
      store.restore(b);
      ADD_FAILURE() << "accepted: " << why;
    } catch (const StoreError& e) {
      EXPECT_THAT(e.what(), HasSubstr("'" + file.string() + "'")) << why;
      EXPECT_THAT(e.what(), HasSubstr(why));
      EXPECT_EQ(e.file(), file);
    }
    EXPECT_EQ(b.active()->version, 1u);
    EXPECT_TRUE(b.staged().has_value());
    EXPECT_EQ(b.history().size(), 1u);
    EXPECT_EQ(read(file), text);  // a failed load never rewrites the file
  };

  // One flipped digit in a value.
  std::string flipped = good;
  flipped[flipped.find("set 2") + 30] ^= 0x01;
  expect_rejected(flipped, "checksum mismatch");
  // Torn write (no checksum line).
  expect_rejected(good.substr(0, good.size() / 2), "no checksum line");
  expect_rejected("", "no checksum line");
  // Consistent checksum but a value that does not match the set's hash.
  {
    GainHistory h = decode_history(good, file);
    h.sets[1].values[0] = 0.5;
    expect_rejected(encode_history(h), "malformed at line 6: hash of version 2 does not match its values");
  }
  // Consistent file of another structure.
  {
    GainHistory h = decode_history(good, file);
    h.controller_class = ControllerClass::CTRL_PID;
    for (auto& s : h.sets) {
      s.controller_class = ControllerClass::CTRL_PID;
      s.hash = gain_set_hash(s);
    }
    expect_rejected(encode_history(h), "holds structure pid, the loop declares pi");
  }
  // Consistent file whose values break the loop's bounds.
  {
    GainHistory h = decode_history(good, file);
    h.sets[1].values[0] = 5.0;
    h.sets[1].hash = gain_set_hash(h.sets[1]);
    expect_rejected(encode_history(h), "does not fit loop 'quad.roll.velocity': history[1] (version 2): values[0] (rho) must be in [-1, 1] (got 5)");
  }
  // Unknown record with a valid checksum.
  {
    std::string body = "sintonia-gains 1\nloop_id quad.roll.velocity\nbogus 1\n";
    char buf[17];
    std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(fnv1a64(body)));
    expect_rejected(body + "checksum " + buf + "\n", "malformed at line 3: unknown record 'bogus'");
  }
  // A second loop_id, structure or active line (found by fuzz_gain_store): the sets' hashes were
  // checked against the first loop_id, so the file would load as another loop's history.
  for (const char* again : {"loop_id other.loop\n", "structure pi\n", "active 1\n"}) {
    std::string body = good.substr(0, good.rfind("checksum ")) + again;
    char buf[17];
    std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(fnv1a64(body)));
    const std::string key = std::string(again).substr(0, std::string(again).find(' '));
    expect_rejected(body + "checksum " + buf + "\n", key + " given twice");
  }
}

TEST_F(GainStoreTest, UnreadableFileIsAnErrorNamingTheFile) {
  GainStore store(dir_);
  // A directory where the file should be: open() works but read() fails (EISDIR).
  std::filesystem::create_directories(store.path_for("quad.roll.velocity"));
  try {
    store.load("quad.roll.velocity");
    FAIL();
  } catch (const StoreError& e) {
    EXPECT_THAT(e.what(), HasSubstr("'" + store.path_for("quad.roll.velocity").string() + "'"));
    EXPECT_THAT(e.what(), HasSubstr("Is a directory"));
  }
}

TEST_F(GainStoreTest, EncodingIsTheDocumentedFormat) {
  GainBook b(pi_spec(), {0.5, 0.0});
  const std::string text = encode_history(history_of(b));
  char hash[17];
  std::snprintf(hash, sizeof hash, "%016llx", static_cast<unsigned long long>(b.active()->hash));
  const std::string body = std::string("sintonia-gains 1\nloop_id quad.roll.velocity\nstructure pi\nactive 1\n") +
                           "set 1 0 " + hash + " 2 rho 0x1p-1 varrho 0x0p+0\n";
  char sum[17];
  std::snprintf(sum, sizeof sum, "%016llx", static_cast<unsigned long long>(fnv1a64(body)));
  EXPECT_EQ(text, body + "checksum " + sum + "\n");
}

}  // namespace
}  // namespace sintonia::controller
