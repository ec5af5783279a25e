// A minimal JSON reader for tests: objects, arrays, numbers, strings, true,
// false, null. Throws std::runtime_error on malformed input.
#pragma once

#include <cctype>
#include <cstdlib>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace osdg2::test {

struct Json {
    enum class Type { Null, Bool, Number, String, Array, Object } type = Type::Null;
    double number = 0;
    bool boolean = false;
    std::string string;
    std::vector<Json> array;
    std::map<std::string, Json> object;

    const Json& operator[](const std::string& key) const {
        auto it = object.find(key);
        if (it == object.end()) throw std::runtime_error("missing key " + key);
        return it->second;
    }
    const Json& operator[](std::size_t index) const { return array.at(index); }
    std::size_t size() const { return type == Type::Array ? array.size() : object.size(); }
    bool has(const std::string& key) const { return object.count(key) != 0; }
};

class JsonParser {
public:
    explicit JsonParser(const std::string& text) : text_(text) {}
    Json parse() {
        Json value = parseValue();
        skip();
        if (position_ != text_.size()) fail("trailing characters");
        return value;
    }

private:
    [[noreturn]] void fail(const std::string& what) {
        throw std::runtime_error("JSON: " + what + " at offset " + std::to_string(position_));
    }
    void skip() {
        while (position_ < text_.size() && std::isspace(static_cast<unsigned char>(text_[position_]))) ++position_;
    }
    char peek() {
        skip();
        if (position_ >= text_.size()) fail("unexpected end");
        return text_[position_];
    }
    void expect(char c) {
        if (peek() != c) fail(std::string("expected '") + c + "'");
        ++position_;
    }
    Json parseValue() {
        const char c = peek();
        Json value;
        if (c == '{') {
            value.type = Json::Type::Object;
            ++position_;
            if (peek() == '}') { ++position_; return value; }
            for (;;) {
                const std::string key = parseString();
                expect(':');
                value.object[key] = parseValue();
                if (peek() == ',') { ++position_; continue; }
                expect('}');
                return value;
            }
        }
        if (c == '[') {
            value.type = Json::Type::Array;
            ++position_;
            if (peek() == ']') { ++position_; return value; }
            for (;;) {
                value.array.push_back(parseValue());
                if (peek() == ',') { ++position_; continue; }
                expect(']');
                return value;
            }
        }
        if (c == '"') {
            value.type = Json::Type::String;
            value.string = parseString();
            return value;
        }
        if (text_.compare(position_, 4, "true") == 0) { position_ += 4; value.type = Json::Type::Bool; value.boolean = true; return value; }
        if (text_.compare(position_, 5, "false") == 0) { position_ += 5; value.type = Json::Type::Bool; return value; }
        if (text_.compare(position_, 4, "null") == 0) { position_ += 4; return value; }
        char* end = nullptr;
        value.number = std::strtod(text_.c_str() + position_, &end);
        if (end == text_.c_str() + position_) fail("expected a value");
        position_ = end - text_.c_str();
        value.type = Json::Type::Number;
        return value;
    }
    std::string parseString() {
        expect('"');
        std::string result;
        while (position_ < text_.size() && text_[position_] != '"') {
            if (text_[position_] == '\\') ++position_;
            if (position_ < text_.size()) result += text_[position_++];
        }
        expect('"');
        return result;
    }
    const std::string& text_;
    std::size_t position_ = 0;
};

inline Json parseJson(const std::string& text) { return JsonParser(text).parse(); }

}  // namespace osdg2::test
