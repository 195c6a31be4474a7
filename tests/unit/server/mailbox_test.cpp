#include <gtest/gtest.h>

#include "session/mailbox.hpp"

namespace powderdem::server {
namespace {

RequestContext context_of(std::string request_id) {
  RequestContext context;
  context.request_id = std::move(request_id);
  return context;
}

TEST(Mailbox, CloseHandsBackTheLettersAndTheStopOrder) {
  Mailbox mailbox;
  ASSERT_EQ(mailbox.post({context_of("query"), v1::Request()}), PostResult::kPosted);
  // A DeleteRun while the run is still being created: the worker has not taken it.
  ASSERT_TRUE(mailbox.order_stop({"the run was deleted", context_of("delete")}));
  const MailboxContents left = mailbox.close();
  ASSERT_EQ(left.letters.size(), 1u);
  EXPECT_EQ(left.letters[0].context.request_id, "query");
  ASSERT_TRUE(left.stop && left.stop->request);
  EXPECT_EQ(left.stop->request->request_id, "delete");
  EXPECT_TRUE(mailbox.closed());
}

TEST(Mailbox, RefusesLettersAndStopOrdersOnceClosed) {
  Mailbox mailbox;
  EXPECT_FALSE(mailbox.close().stop);
  EXPECT_EQ(mailbox.post({context_of("query"), v1::Request()}), PostResult::kClosed);
  EXPECT_FALSE(mailbox.order_stop({"the run was deleted", context_of("delete")}));
  const MailboxContents left = mailbox.close();
  EXPECT_TRUE(left.letters.empty());
  EXPECT_FALSE(left.stop);
}

TEST(Mailbox, RefusesLettersPastItsBoundUntilTheyAreTaken) {
  Mailbox mailbox(3, 1 << 20);
  for (int n = 0; n < 3; ++n) {
    ASSERT_EQ(mailbox.post({context_of("query"), v1::Request()}), PostResult::kPosted);
  }
  EXPECT_EQ(mailbox.post({context_of("query"), v1::Request()}), PostResult::kFull);
  EXPECT_EQ(mailbox.take(std::chrono::steady_clock::now()).letters.size(), 3u);
  EXPECT_EQ(mailbox.post({context_of("query"), v1::Request()}), PostResult::kPosted);
}

TEST(Mailbox, BoundsTheBytesWaiting) {
  Mailbox mailbox(100, 1000);
  v1::Request large;
  large.set_client_id(std::string(600, 'x'));
  EXPECT_EQ(mailbox.post({context_of("first"), large}), PostResult::kPosted);
  EXPECT_EQ(mailbox.post({context_of("second"), large}), PostResult::kFull);
  EXPECT_EQ(mailbox.post({context_of("small"), v1::Request()}), PostResult::kPosted);
}

TEST(Mailbox, TheFirstStopOrderWins) {
  Mailbox mailbox;
  ASSERT_TRUE(mailbox.order_stop({"the run was deleted", context_of("delete")}));
  ASSERT_TRUE(mailbox.order_stop({kShutdownReason, std::nullopt}));
  const MailboxContents taken = mailbox.take(std::chrono::steady_clock::now());
  ASSERT_TRUE(taken.stop);
  EXPECT_EQ(taken.stop->reason, "the run was deleted");
  // The worker then closes the box; the order it hands back is the one already taken.
  const MailboxContents left = mailbox.close();
  ASSERT_TRUE(left.stop && left.stop->request);
  EXPECT_EQ(left.stop->request->request_id, "delete");
}

}  // namespace
}  // namespace powderdem::server
