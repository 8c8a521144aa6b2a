#include "pto/core/world/hypothesis_set.h"

#include "pto/core/base/check.h"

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
  // Each word goes through a full-avalanche mix (MurmurHash3's fmix64) before the next one is
  // folded in. (Plain FNV-1a over whole words does not work: multiplying only carries bits
  // upwards, so the top bit of any word cancelled against the top bit of any other, and {63},
  // {127} and {191} all hashed alike.)
  auto mix = [](std::uint64_t x) {
    x ^= x >> 33;
    x *= 0xff51afd7ed558ccdULL;
    x ^= x >> 33;
    x *= 0xc4ceb9fe1a85ec53ULL;
    x ^= x >> 33;
    return x;
  };
  std::uint64_t h = 1469598103934665603ULL;
  for (auto w : words_) h = mix(h ^ w);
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
