#include "handtrack/io/options_json.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <string>

namespace handtrack {
namespace {

enum class Colour { kRed, kGreen };
std::string ColourName(Colour c) { return c == Colour::kRed ? "red" : "green"; }
Colour ParseColour(const std::string& name) {
  if (name == "red") return Colour::kRed;
  if (name == "green") return Colour::kGreen;
  HT_THROW("colour must be red or green, got '", name, "'");
}

struct Inner {
  int count = 3;
  float radius = 0.1f;
  template <typename Self, typename Visitor>
  static void Fields(Self& self, Visitor& v) {
    v("count", self.count);
    v("radius", self.radius);
  }
};

struct Outer {
  bool on = true;
  double share = 0.25;
  uint64_t seed = 7;
  std::string name = "a";
  Colour colour = Colour::kRed;
  Inner inner;
  template <typename Self, typename Visitor>
  static void Fields(Self& self, Visitor& v) {
    v("on", self.on);
    v("share", self.share);
    v("seed", self.seed);
    v("name", self.name);
    v("colour", self.colour, ColourName, ParseColour);
    v("inner", self.inner);
  }
};

std::string ErrorOf(const OptionsJson& j) {
  try {
    Outer o;
    FromJson(j, &o, "run.json");
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(OptionsJson, WritesEveryFieldInOrderWithShortFloats) {
  const OptionsJson j = ToJson(Outer());
  EXPECT_EQ(j.dump(),
            R"({"on":true,"share":0.25,"seed":7,"name":"a","colour":"red",)"
            R"("inner":{"count":3,"radius":0.1}})");
}

TEST(OptionsJson, RoundTripsChangedValuesExactly) {
  Outer a;
  a.on = false;
  a.share = 1.0 / 3.0;
  a.seed = UINT64_MAX;
  a.name = "b c";
  a.colour = Colour::kGreen;
  a.inner.count = -4;
  a.inner.radius = 0.123456789f;
  Outer b;
  FromJson(OptionsJson::parse(ToJson(a).dump()), &b, "x");
  EXPECT_EQ(b.on, a.on);
  EXPECT_EQ(b.share, a.share);
  EXPECT_EQ(b.seed, a.seed);
  EXPECT_EQ(b.name, a.name);
  EXPECT_EQ(b.colour, a.colour);
  EXPECT_EQ(b.inner.count, a.inner.count);
  EXPECT_EQ(b.inner.radius, a.inner.radius);
  EXPECT_EQ(ToJson(b), ToJson(a));
}

TEST(OptionsJson, AMissingFieldKeepsItsValue) {
  Outer o;
  o.share = 0.5;
  FromJson(OptionsJson::parse(R"({"inner": {"count": 9}})"), &o, "x");
  EXPECT_EQ(o.share, 0.5);
  EXPECT_EQ(o.inner.count, 9);
  EXPECT_EQ(o.inner.radius, 0.1f);
}

TEST(OptionsJson, BadFieldsNameTheSourceAndThePath) {
  EXPECT_EQ(ErrorOf(OptionsJson::parse(R"({"inner": {"cnt": 1}})")),
            "run.json: unknown option 'inner.cnt'");
  EXPECT_EQ(ErrorOf(OptionsJson::parse(R"({"inner": {"count": 1.5}})")),
            "run.json: inner.count: expected an integer, got 1.5");
  EXPECT_EQ(ErrorOf(OptionsJson::parse(R"({"on": 1})")),
            "run.json: on: expected true or false, got 1");
  EXPECT_EQ(ErrorOf(OptionsJson::parse(R"({"share": "x"})")),
            "run.json: share: expected a number, got \"x\"");
  EXPECT_EQ(ErrorOf(OptionsJson::parse(R"({"inner": 3})")),
            "run.json: inner must be a JSON object, got 3");
  EXPECT_EQ(ErrorOf(OptionsJson::parse(R"({"colour": "blue"})")),
            "run.json: colour: colour must be red or green, got 'blue'");
  EXPECT_NE(ErrorOf(OptionsJson::parse(R"({"seed": -1})")).find("seed"),
            std::string::npos);
  EXPECT_NE(ErrorOf(OptionsJson::parse(R"({"inner": {"count": 3000000000}})"))
                .find("an integer in [-2147483648, 2147483647]"),
            std::string::npos);
  EXPECT_EQ(ErrorOf(OptionsJson::parse("[1]")),
            "run.json: the options must be a JSON object, got [1]");
}

TEST(OptionsJson, ReadJsonFileNamesTheFile) {
  const auto dir = std::filesystem::temp_directory_path();
  try {
    ReadJsonFile(dir / "handtrack_no_such_file.json");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("handtrack_no_such_file.json"),
              std::string::npos);
  }
  EXPECT_THROW(ReadJsonFile(dir), Error);
}

}  // namespace
}  // namespace handtrack
