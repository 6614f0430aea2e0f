// A small JSON writer for khepd's run report (summary.json): values are
// appended in order, separators and quoting are its business, so a caller
// cannot leave a comma out or an unescaped quote in. The layout is fixed:
// ", " between members and elements and ": " after a key, with a line
// break only where the caller asks for one (Break), so the text a person
// reads has one drop-off per line.
//
// Not a validator: a key outside an object, or an End without its Begin,
// is a programmer error (KHEP_CHECK-style abort), not bad input.
#ifndef KHEP_HOST_APP_JSON_WRITER_HPP_
#define KHEP_HOST_APP_JSON_WRITER_HPP_

#include <cstdint>
#include <string>
#include <vector>

namespace khep::app {

class JsonWriter {
 public:
  JsonWriter& BeginObject();
  JsonWriter& EndObject();
  JsonWriter& BeginArray();
  JsonWriter& EndArray();
  // The key of the next member; inside an object only.
  JsonWriter& Key(const std::string& key);

  // A string, with '"' and '\' escaped and control characters as \u00XX.
  JsonWriter& String(const std::string& s);
  // A number printed with the printf format fmt (one double conversion,
  // e.g. "%.3f"); null when v is NaN or infinite.
  JsonWriter& Number(double v, const char* fmt = "%.6f");
  JsonWriter& Int(int64_t v);
  JsonWriter& UInt(uint64_t v);
  JsonWriter& Bool(bool v);
  JsonWriter& Null();
  // Text that is already a JSON value (a number read from a file as is).
  JsonWriter& Raw(const std::string& json_value);

  // The next member or element starts on a new line, indented by `indent`
  // spaces (after its comma).
  JsonWriter& Break(int indent);

  // The text so far; whole once every Begin has its End.
  const std::string& text() const { return out_; }

 private:
  // Comma and space (or line break) before a member or an element.
  void Separate();
  void BeforeValue();

  std::string out_;
  std::vector<bool> first_;   // per open container: nothing in it yet
  std::vector<bool> object_;  // per open container: an object (else an array)
  bool after_key_ = false;
  int break_indent_ = -1;  // >= 0: a break is pending
};

// s as a JSON string literal, quotes included (JsonWriter::String's text).
std::string JsonQuote(const std::string& s);

}  // namespace khep::app

#endif  // KHEP_HOST_APP_JSON_WRITER_HPP_
