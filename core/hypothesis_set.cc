#include "pto/core/hypothesis_set.h"

#include "pto/core/check.h"

namespace pto::core {

HypothesisSet::HypothesisSet(int size, bool full)
    : size_(size), words_((static_cast<std::size_t>(size) + 63) / 64, 0) {
  PTO_DEMAND(size >= 0);
  if (full) {
    for (auto& w : words_) w = ~std::uint64_t{0};
    const int tail = size & 63;
    if (tail != 0) words_.back() = (std::uint64_t{1} << tail) - 1;
  }
}

void HypothesisSet::clear() {
  for (auto& w : words_) w = 0;
}

bool HypothesisSet::empty() const {
  for (auto w : words_) {
    if (w != 0) return false;
  }
  return true;
}

int HypothesisSet::count() const {
  int n = 0;
  for (auto w : words_) n += __builtin_popcountll(w);
  return n;
}

bool HypothesisSet::isSubsetOf(const HypothesisSet& other) const {
  PTO_ASSERT(size_ == other.size_);
  for (std::size_t i = 0; i < words_.size(); ++i) {
    if ((words_[i] & ~other.words_[i]) != 0) return false;
  }
  return true;
}

bool HypothesisSet::intersects(const HypothesisSet& other) const {
  PTO_ASSERT(size_ == other.size_);
  for (std::size_t i = 0; i < words_.size(); ++i) {
    if ((words_[i] & other.words_[i]) != 0) return true;
  }
  return false;
}

HypothesisSet& HypothesisSet::operator&=(const HypothesisSet& other) {
  PTO_ASSERT(size_ == other.size_);
  for (std::size_t i = 0; i < words_.size(); ++i) words_[i] &= other.words_[i];
  return *this;
}

HypothesisSet& HypothesisSet::operator|=(const HypothesisSet& other) {
  PTO_ASSERT(size_ == other.size_);
  for (std::size_t i = 0; i < words_.size(); ++i) words_[i] |= other.words_[i];
  return *this;
}

HypothesisSet& HypothesisSet::subtract(const HypothesisSet& other) {
  PTO_ASSERT(size_ == other.size_);
  for (std::size_t i = 0; i < words_.size(); ++i) words_[i] &= ~other.words_[i];
  return *this;
}

std::vector<int> HypothesisSet::indices() const {
  std::vector<int> out;
  forEach([&](int h) { out.push_back(h); });
  return out;
}

std::size_t HypothesisSet::hash() const {
  // FNV-1a over the words, then a final mix.
  std::uint64_t h = 1469598103934665603ULL;
  for (auto w : words_) {
    h ^= w;
    h *= 1099511628211ULL;
  }
  h ^= h >> 33;
  h *= 0xff51afd7ed558ccdULL;
  h ^= h >> 33;
  return static_cast<std::size_t>(h);
}

std::string HypothesisSet::toString() const {
  std::string out = "{";
  bool first = true;
  forEach([&](int h) {
    if (!first) out += ",";
    out += std::to_string(h);
    first = false;
  });
  return out + "}";
}

}  // namespace pto::core
