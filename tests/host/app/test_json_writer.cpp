// JsonWriter: separators, quoting, number formats, null for non-finite
// numbers, and the line breaks summary.json asks for.
#include <cmath>
#include <limits>
#include <string>

#include "khep/app/json_writer.hpp"

#include "cmocka_cpp.hpp"

namespace {

using khep::app::JsonQuote;
using khep::app::JsonWriter;

void test_members_and_elements_are_separated(void** state) {
  (void)state;
  JsonWriter w;
  w.BeginObject()
      .Key("a")
      .Int(1)
      .Key("b")
      .BeginArray()
      .Int(-2)
      .UInt(3)
      .Bool(true)
      .Null()
      .EndArray()
      .Key("c")
      .BeginObject()
      .EndObject()
      .Key("d")
      .BeginArray()
      .EndArray()
      .EndObject();
  assert_string_equal(w.text().c_str(),
                      "{\"a\": 1, \"b\": [-2, 3, true, null], \"c\": {}, \"d\": []}");
}

void test_numbers_use_their_format(void** state) {
  (void)state;
  JsonWriter w;
  w.BeginArray()
      .Number(0.1234567)
      .Number(2.5, "%.3f")
      .Number(1.0 / 3.0, "%.4f")
      .Number(std::nan(""))
      .Number(std::numeric_limits<double>::infinity(), "%.3f")
      .Raw("42")
      .EndArray();
  assert_string_equal(w.text().c_str(), "[0.123457, 2.500, 0.3333, null, null, 42]");
}

void test_strings_are_escaped(void** state) {
  (void)state;
  assert_string_equal(JsonQuote("plain").c_str(), "\"plain\"");
  assert_string_equal(JsonQuote("a\"b\\c").c_str(), "\"a\\\"b\\\\c\"");
  assert_string_equal(JsonQuote(std::string("t\tn\n")).c_str(), "\"t\\u0009n\\u000a\"");
  JsonWriter w;
  w.BeginObject().Key("k\"").String("v\\").EndObject();
  assert_string_equal(w.text().c_str(), "{\"k\\\"\": \"v\\\\\"}");
}

void test_breaks_start_a_new_line(void** state) {
  (void)state;
  // summary.json's layout: a member on its own line, array elements on
  // their own lines, and no break before a closing bracket.
  JsonWriter w;
  w.BeginObject().Key("n").Int(1);
  w.Break(1).Key("list").BeginArray();
  w.Break(3).BeginObject().Key("i").Int(0).EndObject();
  w.Break(3).BeginObject().Key("i").Int(1).EndObject();
  w.EndArray();
  w.Break(1).Key("empty").BeginArray().EndArray();
  w.Break(1).Key("end").Bool(false).EndObject();
  assert_string_equal(w.text().c_str(),
                      "{\"n\": 1,\n \"list\": [\n   {\"i\": 0},\n   {\"i\": 1}],\n"
                      " \"empty\": [],\n \"end\": false}");
  // A break as the first member: a new line, no comma.
  JsonWriter first;
  first.BeginArray().Break(2).Int(7).EndArray();
  assert_string_equal(first.text().c_str(), "[\n  7]");
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_members_and_elements_are_separated),
      cmocka_unit_test(test_numbers_use_their_format),
      cmocka_unit_test(test_strings_are_escaped),
      cmocka_unit_test(test_breaks_start_a_new_line),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
