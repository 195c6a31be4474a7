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
  ASSERT_TRUE(mailbox.post({context_of("query"), v1::Request()}));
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
  EXPECT_FALSE(mailbox.post({context_of("query"), v1::Request()}));
  EXPECT_FALSE(mailbox.order_stop({"the run was deleted", context_of("delete")}));
  const MailboxContents left = mailbox.close();
  EXPECT_TRUE(left.letters.empty());
  EXPECT_FALSE(left.stop);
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
