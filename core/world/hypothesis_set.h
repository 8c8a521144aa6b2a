#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace pto::core {

/// A set of world hypotheses as a bitset of any size (one bit per hypothesis index). Used for
/// beliefs and for the validity and goal masks of roadmap vertices and edges. Copyable value.
class HypothesisSet {
 public:
  HypothesisSet() = default;
  /// An empty set over `size` hypotheses, or the full set when `full` is true.
  explicit HypothesisSet(int size, bool full = false);

  [[nodiscard]] int size() const { return size_; }
  [[nodiscard]] bool test(int h) const { return (words_[h >> 6] >> (h & 63)) & 1U; }
  void set(int h) { words_[h >> 6] |= std::uint64_t{1} << (h & 63); }
  void reset(int h) { words_[h >> 6] &= ~(std::uint64_t{1} << (h & 63)); }
  void clear();

  [[nodiscard]] bool empty() const;
  [[nodiscard]] int count() const;
  /// True when every hypothesis of this set is also in `other`. (Inline: the planner's
  /// hottest test.)
  [[nodiscard]] bool isSubsetOf(const HypothesisSet& other) const {
    const std::size_t n = words_.size();
    const std::uint64_t* a = words_.data();
    const std::uint64_t* b = other.words_.data();
    for (std::size_t i = 0; i < n; ++i) {
      if ((a[i] & ~b[i]) != 0) return false;
    }
    return true;
  }
  /// isSubsetOf against raw words of a set of the same size (flat mask storage).
  [[nodiscard]] bool isSubsetOfWords(const std::uint64_t* other) const {
    const std::size_t n = words_.size();
    for (std::size_t i = 0; i < n; ++i) {
      if ((words_[i] & ~other[i]) != 0) return false;
    }
    return true;
  }
  [[nodiscard]] const std::uint64_t* words() const { return words_.data(); }
  [[nodiscard]] int wordCount() const { return static_cast<int>(words_.size()); }
  /// The set's first 64 hypotheses.
  [[nodiscard]] std::uint64_t firstWord() const { return words_.empty() ? 0 : words_[0]; }
  /// Builds a set of `size` hypotheses from raw words (as stored from another set of that size:
  /// bits past `size` must be clear).
  static HypothesisSet fromWords(int size, const std::uint64_t* words) {
    HypothesisSet s(size);
    for (std::size_t i = 0; i < s.words_.size(); ++i) s.words_[i] = words[i];
    return s;
  }
  [[nodiscard]] bool intersects(const HypothesisSet& other) const {
    const std::size_t n = words_.size();
    for (std::size_t i = 0; i < n; ++i) {
      if ((words_[i] & other.words_[i]) != 0) return true;
    }
    return false;
  }

  HypothesisSet& operator&=(const HypothesisSet& other);
  HypothesisSet& operator|=(const HypothesisSet& other);
  /// Removes the hypotheses of `other` from this set.
  HypothesisSet& subtract(const HypothesisSet& other);
  friend HypothesisSet operator&(HypothesisSet a, const HypothesisSet& b) { return a &= b; }
  friend HypothesisSet operator|(HypothesisSet a, const HypothesisSet& b) { return a |= b; }

  bool operator==(const HypothesisSet& other) const {
    return size_ == other.size_ && words_ == other.words_;
  }
  bool operator!=(const HypothesisSet& other) const { return !(*this == other); }

  [[nodiscard]] std::vector<int> indices() const;
  [[nodiscard]] std::size_t hash() const;
  /// "{0,3,5}" for messages and tests.
  [[nodiscard]] std::string toString() const;

  /// Calls f(h) for every member in increasing order.
  template <typename F>
  void forEach(F&& f) const {
    for (std::size_t w = 0; w < words_.size(); ++w) {
      std::uint64_t bits = words_[w];
      while (bits != 0) {
        const int b = __builtin_ctzll(bits);
        f(static_cast<int>(w * 64) + b);
        bits &= bits - 1;
      }
    }
  }

 private:
  int size_ = 0;
  std::vector<std::uint64_t> words_;
};

struct HypothesisSetHash {
  std::size_t operator()(const HypothesisSet& s) const { return s.hash(); }
};

}  // namespace pto::core
