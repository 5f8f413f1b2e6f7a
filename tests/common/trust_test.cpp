// Who holds a role, and how rejections are counted and logged (hil/common/trust.hpp): the rules
// every consumer applies to a shared domain (docs/topics.md, "Who may write what").
#include "hil/common/trust.hpp"

#include <string>

#include <gtest/gtest.h>

namespace {

using hil::common::GuidPrefix;
using hil::common::RejectionLog;
using hil::common::RejectReason;
using hil::common::RoleBook;

constexpr std::int64_t kLost = 500'000'000;  // 500 ms
constexpr std::int64_t kMs = 1'000'000;

GuidPrefix prefix(std::uint8_t last) {
  GuidPrefix p{};
  p[0] = 0x01;
  p[1] = 0x0f;
  p[11] = last;
  return p;
}

RejectionLog::Writer writer(std::uint8_t last) {
  RejectionLog::Writer w{};
  w[11] = last;
  w[15] = 0x03;
  return w;
}

TEST(RoleBook, OneLiveClaimantIsTheHolder) {
  RoleBook book(kLost);
  book.watch("plant");
  EXPECT_FALSE(book.holder("plant", 7, 0));
  book.observe("plant", prefix(1), 100, "host-a", 0, false, 10 * kMs);
  ASSERT_TRUE(book.holder("plant", 7, 20 * kMs));  // no run yet: it is about to take this one
  EXPECT_EQ(book.holder("plant", 7, 20 * kMs)->pid, 100);
  book.observe("plant", prefix(1), 100, "host-a", 7, false, 30 * kMs);
  EXPECT_EQ(book.holder("plant", 7, 40 * kMs)->prefix, prefix(1));
  EXPECT_FALSE(book.holder("plant", 8, 40 * kMs))
      << "a participant of run 7 holds nothing in run 8";
  EXPECT_EQ(book.conflict("plant", 7, 40 * kMs), "");
}

TEST(RoleBook, UnwatchedRolesAreNotRecorded) {
  RoleBook book(kLost);
  book.watch("plant");
  book.observe("made-up", prefix(1), 1, "h", 0, false, 0);
  EXPECT_FALSE(book.holder("made-up", 0, 0));
  EXPECT_FALSE(book.pin("made-up", 0, 0));
}

TEST(RoleBook, TwoLiveClaimantsAreAConflictNamingBoth) {
  RoleBook book(kLost);
  book.watch("plant");
  book.observe("plant", prefix(1), 100, "host-a", 7, false, 0);
  book.observe("plant", prefix(2), 200, "host-b", 7, false, 1 * kMs);
  EXPECT_FALSE(book.holder("plant", 7, 2 * kMs));
  EXPECT_FALSE(book.pin("plant", 7, 2 * kMs));
  const std::string conflict = book.conflict("plant", 7, 2 * kMs);
  EXPECT_NE(conflict.find("2 participants claim the role plant"), std::string::npos) << conflict;
  EXPECT_NE(conflict.find("pid 100 on host-a, participant 01.0f."), std::string::npos) << conflict;
  EXPECT_NE(conflict.find("pid 200 on host-b"), std::string::npos) << conflict;
  // Another run's plant is no conflict for run 7, but run 0 ("any run") sees both.
  book.observe("plant", prefix(2), 200, "host-b", 9, false, 3 * kMs);
  EXPECT_EQ(book.conflict("plant", 7, 4 * kMs), "");
  EXPECT_NE(book.conflict("plant", 0, 4 * kMs), "");
}

TEST(RoleBook, AGoneOrEndedClaimantNoLongerCounts) {
  RoleBook book(kLost);
  book.watch("clock");
  book.observe("clock", prefix(1), 100, "h", 7, false, 0);
  book.observe("clock", prefix(2), 200, "h", 8, false, 400 * kMs);
  EXPECT_NE(book.conflict("clock", 0, 450 * kMs), "");
  // The first one's heartbeat stops: after 500 ms it is gone.
  EXPECT_EQ(book.conflict("clock", 0, 501 * kMs), "");
  EXPECT_EQ(book.holder("clock", 0, 501 * kMs)->prefix, prefix(2));
  // A participant whose last status says it ended claims nothing, even before its lease.
  book.observe("clock", prefix(3), 300, "h", 9, false, 600 * kMs);
  book.observe("clock", prefix(2), 200, "h", 8, true, 610 * kMs);
  EXPECT_EQ(book.conflict("clock", 0, 620 * kMs), "");
  EXPECT_EQ(book.holder("clock", 0, 620 * kMs)->prefix, prefix(3));
}

TEST(RoleBook, PinnedHolderStaysWhateverComesLater) {
  RoleBook book(kLost);
  book.watch("plant");
  EXPECT_FALSE(book.is_holder("plant", prefix(1))) << "nothing is the holder before a pin";
  book.observe("plant", prefix(1), 100, "h", 7, false, 0);
  ASSERT_TRUE(book.pin("plant", 7, 1 * kMs));
  EXPECT_TRUE(book.is_holder("plant", prefix(1)));
  EXPECT_FALSE(book.is_holder("plant", prefix(2)));
  // A second claimant later, and the holder's heartbeat lapsing, change nothing about the pin.
  book.observe("plant", prefix(2), 200, "h", 7, false, 2 * kMs);
  EXPECT_TRUE(book.is_holder("plant", prefix(1)));
  EXPECT_FALSE(book.is_holder("plant", prefix(2)));
  EXPECT_TRUE(book.is_holder("plant", prefix(1)));
  EXPECT_TRUE(book.pin("plant", 7, 10'000 * kMs));
  EXPECT_EQ(book.pinned("plant")->prefix, prefix(1));
}

TEST(RoleBook, AnyoneMayBeARoleUntilItIsPinned) {
  RoleBook book(kLost);
  book.watch("clock");
  EXPECT_TRUE(book.may_be("clock", prefix(1)));
  EXPECT_TRUE(book.may_be("clock", prefix(2)));
  book.observe("clock", prefix(1), 100, "h", 0, false, 0);
  ASSERT_TRUE(book.pin("clock", 0, 1 * kMs));
  EXPECT_TRUE(book.may_be("clock", prefix(1)));
  EXPECT_FALSE(book.may_be("clock", prefix(2)));
  EXPECT_TRUE(book.may_be("plant", prefix(2))) << "a role not pinned";
}

TEST(RoleBook, AFloodOfClaimantsIsBounded) {
  RoleBook book(kLost);
  book.watch("plant");
  for (int i = 0; i < 1000; ++i) {
    book.observe("plant", prefix(static_cast<std::uint8_t>(i % 256)), i, "h", 7, false, i);
  }
  const std::string conflict = book.conflict("plant", 7, 1000);
  EXPECT_NE(conflict.find(std::to_string(RoleBook::kMaxClaims) + " participants claim"),
            std::string::npos)
      << conflict;
}

TEST(RejectionLog, FirstOfEachKindIsLoggedTheRestCounted) {
  RejectionLog log;
  EXPECT_TRUE(log.count("hil/plant/state", writer(1), RejectReason::kForeignWriter));
  for (int i = 0; i < 999; ++i) {
    EXPECT_FALSE(log.count("hil/plant/state", writer(1), RejectReason::kForeignWriter));
  }
  EXPECT_TRUE(log.count("hil/plant/state", writer(1), RejectReason::kStep)) << "another reason";
  EXPECT_TRUE(log.count("hil/plant/state", writer(2), RejectReason::kForeignWriter))
      << "another writer";
  EXPECT_TRUE(log.count("hil/actuator/output", writer(1), RejectReason::kForeignWriter))
      << "another topic";
  EXPECT_EQ(log.total(), 1003u);
  const auto counts = log.by_reason();
  EXPECT_EQ(counts[static_cast<std::size_t>(RejectReason::kForeignWriter)], 1002u);
  EXPECT_EQ(counts[static_cast<std::size_t>(RejectReason::kStep)], 1u);
  EXPECT_EQ(log.foreign_writers(), 2u);
}

TEST(RejectionLog, SummaryCoversWhatCameSinceTheLastOne) {
  RejectionLog log;
  EXPECT_EQ(log.take_summary(1'000 * kMs), "");
  for (int i = 0; i < 5; ++i) log.count("t", writer(1), RejectReason::kForeignWriter);
  log.count("t", writer(1), RejectReason::kValue);
  EXPECT_EQ(log.take_summary(2'000 * kMs),
            "6 samples rejected in the last 1.0 s: foreign_writer 5, value 1");
  EXPECT_EQ(log.take_summary(3'000 * kMs), "");
  log.count("t", writer(1), RejectReason::kOtherRun);
  EXPECT_EQ(log.take_summary(5'500 * kMs), "1 sample rejected in the last 2.5 s: other_run 1");
}

TEST(RejectionLog, AtMostOneSummaryASecondTheRestCarriedOver) {
  RejectionLog log;
  log.count("t", writer(1), RejectReason::kStep);
  EXPECT_EQ(log.take_summary(1'000 * kMs), "1 sample rejected: step 1");
  log.count("t", writer(1), RejectReason::kStep);
  EXPECT_EQ(log.take_summary(1'500 * kMs), "") << "half a second after the last summary";
  log.count("t", writer(1), RejectReason::kStep);
  EXPECT_EQ(log.take_summary(2'000 * kMs), "2 samples rejected in the last 1.0 s: step 2");
}

TEST(RejectionLog, ManyDistinctWritersAreCountedNotRemembered) {
  RejectionLog log;
  std::size_t logged = 0;
  for (int i = 0; i < 2000; ++i) {
    RejectionLog::Writer w{};
    w[0] = static_cast<std::uint8_t>(i & 0xff);
    w[1] = static_cast<std::uint8_t>(i >> 8);
    logged += log.count("t", w, RejectReason::kForeignWriter) ? 1 : 0;
  }
  EXPECT_EQ(logged, RejectionLog::kMaxKeys);
  EXPECT_EQ(log.total(), 2000u);
  EXPECT_EQ(log.foreign_writers(), RejectionLog::kMaxKeys);
}

}  // namespace
