// Tokens of text file formats (OBJ, PLY, OFF headers): whitespace, tokens, numbers that parse
// whole or not at all, and the checks that tell a text file from binary data. Header-only.
#pragma once

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cstddef>
#include <string_view>
#include <system_error>
#include <vector>

namespace windworn::detail {

inline bool isSpace(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v';
}

/// True when the text holds bytes a text mesh format never has (NUL, most control characters).
inline bool looksBinary(std::string_view text) {
  const size_t n = std::min<size_t>(text.size(), 1 << 16);
  size_t bad = 0;
  for (size_t i = 0; i < n; ++i) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    if (c == 0) return true;
    if (c < 32 && !isSpace(char(c))) ++bad;
  }
  return bad > n / 100 + 1;
}

/// True when some whitespace-separated token of the text parses as NaN or infinity.
inline bool hasNonFiniteToken(std::string_view text) {
  size_t i = 0;
  while (i < text.size()) {
    while (i < text.size() && isSpace(text[i])) ++i;
    size_t j = i;
    while (j < text.size() && !isSpace(text[j])) ++j;
    if (j > i) {
      std::string_view tok = text.substr(i, j - i);
      if (tok[0] == '+' || tok[0] == '-') tok.remove_prefix(1);
      if (tok.size() >= 3) {
        const char a = char(tolower(tok[0])), b = char(tolower(tok[1])), c = char(tolower(tok[2]));
        if ((a == 'n' && b == 'a' && c == 'n') || (a == 'i' && b == 'n' && c == 'f')) return true;
      }
    }
    i = j;
  }
  return false;
}

inline bool parseDouble(std::string_view tok, double& v) {
  if (!tok.empty() && tok[0] == '+') tok.remove_prefix(1);
  const auto r = std::from_chars(tok.data(), tok.data() + tok.size(), v);
  return r.ec == std::errc() && r.ptr == tok.data() + tok.size();
}

inline bool parseInt(std::string_view tok, long long& v) {
  if (!tok.empty() && tok[0] == '+') tok.remove_prefix(1);
  const auto r = std::from_chars(tok.data(), tok.data() + tok.size(), v);
  return r.ec == std::errc() && r.ptr == tok.data() + tok.size();
}

/// Splits a line into whitespace-separated tokens.
inline void tokenize(std::string_view line, std::vector<std::string_view>& out) {
  out.clear();
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && isSpace(line[i])) ++i;
    size_t j = i;
    while (j < line.size() && !isSpace(line[j])) ++j;
    if (j > i) out.push_back(line.substr(i, j - i));
    i = j;
  }
}

}  // namespace windworn::detail
