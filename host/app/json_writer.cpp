#include "khep/app/json_writer.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>

namespace khep::app {
namespace {

void Require(bool ok, const char* why) {
  if (ok) return;
  std::cerr << "khepd: JsonWriter misused: " << why << "\n";
  std::abort();
}

}  // namespace

std::string JsonQuote(const std::string& s) {
  std::string o = "\"";
  for (char ch : s) {
    if (ch == '"' || ch == '\\') {
      o += '\\';
      o += ch;
    } else if (static_cast<unsigned char>(ch) < 0x20) {
      char b[8];
      std::snprintf(b, sizeof(b), "\\u%04x", ch);
      o += b;
    } else {
      o += ch;
    }
  }
  return o + "\"";
}

void JsonWriter::Separate() {
  if (first_.empty()) return;
  if (!first_.back()) out_ += ',';
  if (break_indent_ >= 0) {
    out_ += '\n';
    out_.append(static_cast<size_t>(break_indent_), ' ');
  } else if (!first_.back()) {
    out_ += ' ';
  }
  break_indent_ = -1;
  first_.back() = false;
}

void JsonWriter::BeforeValue() {
  if (after_key_) {
    after_key_ = false;
    return;
  }
  Require(first_.empty() || !object_.back(), "a value in an object without its key");
  Separate();
}

JsonWriter& JsonWriter::BeginObject() {
  BeforeValue();
  out_ += '{';
  first_.push_back(true);
  object_.push_back(true);
  return *this;
}

JsonWriter& JsonWriter::EndObject() {
  Require(!object_.empty() && object_.back() && !after_key_, "EndObject without an object");
  out_ += '}';
  first_.pop_back();
  object_.pop_back();
  break_indent_ = -1;
  return *this;
}

JsonWriter& JsonWriter::BeginArray() {
  BeforeValue();
  out_ += '[';
  first_.push_back(true);
  object_.push_back(false);
  return *this;
}

JsonWriter& JsonWriter::EndArray() {
  Require(!object_.empty() && !object_.back(), "EndArray without an array");
  out_ += ']';
  first_.pop_back();
  object_.pop_back();
  break_indent_ = -1;
  return *this;
}

JsonWriter& JsonWriter::Key(const std::string& key) {
  Require(!object_.empty() && object_.back() && !after_key_, "a key outside an object");
  Separate();
  out_ += JsonQuote(key);
  out_ += ": ";
  after_key_ = true;
  return *this;
}

JsonWriter& JsonWriter::String(const std::string& s) {
  BeforeValue();
  out_ += JsonQuote(s);
  return *this;
}

JsonWriter& JsonWriter::Number(double v, const char* fmt) {
  if (!std::isfinite(v)) return Null();
  char b[64];
  std::snprintf(b, sizeof(b), fmt, v);
  return Raw(b);
}

JsonWriter& JsonWriter::Int(int64_t v) { return Raw(std::to_string(v)); }

JsonWriter& JsonWriter::UInt(uint64_t v) { return Raw(std::to_string(v)); }

JsonWriter& JsonWriter::Bool(bool v) { return Raw(v ? "true" : "false"); }

JsonWriter& JsonWriter::Null() { return Raw("null"); }

JsonWriter& JsonWriter::Raw(const std::string& json_value) {
  BeforeValue();
  out_ += json_value;
  return *this;
}

JsonWriter& JsonWriter::Break(int indent) {
  break_indent_ = indent;
  return *this;
}

}  // namespace khep::app
