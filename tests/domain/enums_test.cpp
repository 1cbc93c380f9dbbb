// Every enum of the convoy in all its forms: its text (one string table, domain/enums.hpp), its
// wire form (convoy.idl, convert/wire.hpp) and its record form (record.proto,
// convert/record.hpp). Each test walks every value, so a value added without its conversions
// fails here (and the switches without a default fail to compile with -Werror=switch).
#include <gtest/gtest.h>

#include <set>
#include <string>

#include "convoy/convert/record.hpp"
#include "convoy/convert/wire.hpp"
#include "convoy/domain/enums.hpp"

namespace convoy::domain {
namespace {

namespace pb = record::proto;

// The wire's unscoped enums have no count: every value below this bound that converts is
// counted, and the count must equal the domain enum's.
constexpr int kWireProbe = 64;

template <class Enum, std::size_t N, class FromString>
void ExpectTextRoundTrip(const std::array<Enum, N>& all, FromString from_string) {
  std::set<std::string> seen;
  for (Enum value : all) {
    const std::string text = ToString(value);
    EXPECT_NE(text, "unknown");
    EXPECT_TRUE(seen.insert(text).second) << "duplicate text " << text;
    const auto back = from_string(text);
    ASSERT_TRUE(back.has_value()) << text;
    EXPECT_EQ(*back, value) << text;
  }
  EXPECT_FALSE(from_string("").has_value());
  EXPECT_FALSE(from_string("no such value").has_value());
}

TEST(DomainEnums, RoleInEveryForm) {
  ExpectTextRoundTrip(kAllRoles, RoleFromString);
  for (Role role : kAllRoles) {
    EXPECT_EQ(convert::FromMsg(convert::ToMsg(role)), role) << ToString(role);
    EXPECT_EQ(convert::FromProto(convert::ToProto(role)), role) << ToString(role);
  }
  int wire_values = 0;
  for (int raw = 0; raw < kWireProbe; ++raw) {
    if (convert::FromMsg(static_cast<msg::RobotRole>(raw))) ++wire_values;
  }
  EXPECT_EQ(wire_values, static_cast<int>(kAllRoles.size()));
  EXPECT_FALSE(convert::FromProto(pb::ROLE_UNSPECIFIED));
  EXPECT_FALSE(convert::FromProto(static_cast<pb::Role>(99)));
}

TEST(DomainEnums, AgentModeInEveryForm) {
  ExpectTextRoundTrip(kAllAgentModes, AgentModeFromString);
  for (AgentMode mode : kAllAgentModes) {
    EXPECT_EQ(convert::FromMsg(convert::ToMsg(mode)), mode) << ToString(mode);
  }
  int wire_values = 0;
  for (int raw = 0; raw < kWireProbe; ++raw) {
    if (convert::FromMsg(static_cast<msg::AgentMode>(raw))) ++wire_values;
  }
  EXPECT_EQ(wire_values, static_cast<int>(kAllAgentModes.size()));
}

TEST(DomainEnums, StepStatusInEveryFormWithNotRun) {
  std::vector<std::optional<control::StepStatus>> all(kAllStepStatuses.begin(),
                                                      kAllStepStatuses.end());
  all.push_back(std::nullopt);  // no controller step ran
  std::set<std::string> seen;
  for (const std::optional<control::StepStatus>& status : all) {
    const std::string text = StepStatusText(status);
    EXPECT_NE(text, "unknown");
    EXPECT_TRUE(seen.insert(text).second) << text;
    std::optional<control::StepStatus> back = control::StepStatus::kStepMismatch;
    ASSERT_TRUE(StepStatusFromText(text, back)) << text;
    EXPECT_EQ(back, status) << text;
    back = control::StepStatus::kStepMismatch;
    ASSERT_TRUE(convert::FromMsg(convert::ToMsg(status), back)) << text;
    EXPECT_EQ(back, status) << text;
    back = control::StepStatus::kStepMismatch;
    ASSERT_TRUE(convert::FromProto(convert::ToProto(status), back)) << text;
    EXPECT_EQ(back, status) << text;
  }
  std::optional<control::StepStatus> ignored;
  EXPECT_FALSE(StepStatusFromText("fine", ignored));
  int wire_values = 0;
  for (int raw = 0; raw < kWireProbe; ++raw) {
    if (convert::FromMsg(static_cast<msg::ControllerStepStatus>(raw), ignored)) ++wire_values;
  }
  EXPECT_EQ(wire_values, static_cast<int>(all.size()));
  EXPECT_FALSE(convert::FromProto(static_cast<pb::StepStatus>(99), ignored));
}

TEST(DomainEnums, EventKindTextRoundTripsAndFitsTheWire) {
  ExpectTextRoundTrip(kAllEventKinds, EventKindFromString);
  for (EventKind kind : kAllEventKinds) {
    // msg::RunEvent.kind is a string<32>: every kind must fit whole.
    EXPECT_LE(std::string(ToString(kind)).size(), 31u) << ToString(kind);
    const RunEvent event{1.25, kind, 7, "detail"};
    std::string why;
    const std::optional<RunEvent> back = convert::FromMsg(convert::ToMsg(event), &why);
    ASSERT_TRUE(back) << why;
    EXPECT_EQ(back->kind, kind);
    EXPECT_EQ(back->t_s, 1.25);
    EXPECT_EQ(back->robot_id, 7);
    EXPECT_EQ(back->detail, "detail");
    pb::Event record;
    convert::ToProto(event, &record);
    EXPECT_EQ(EventKindFromString(record.kind()), kind);
  }
  msg::RunEvent unknown = convert::ToMsg(RunEvent{0.0, EventKind::kRobotLost, 1, ""});
  unknown.kind("exploded");
  std::string why;
  EXPECT_FALSE(convert::FromMsg(unknown, &why));
  EXPECT_NE(why.find("'exploded'"), std::string::npos) << why;
}

}  // namespace
}  // namespace convoy::domain
