// A stand-in for libFuzzer in builds without it (gcc): runs LLVMFuzzerTestOneInput on every file
// of a seed corpus, then on deterministic mutations of them (fixed seed), and reports executions
// per second. Usage: <target> CORPUS_DIR [MUTATIONS] [SEED]
//
// On a crash or abort the input being run is written to ./crash-driver-<index> first, so it can be
// minimised and kept in the corpus.

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace {

using Bytes = std::vector<std::uint8_t>;

// The input being run, for the signal handler.
const Bytes* g_current = nullptr;
char g_crash_path[64] = "crash-driver";

void onFatalSignal(int signal) {
  if (g_current != nullptr) {
    const int fd = ::open(g_crash_path, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      if (::write(fd, g_current->data(), g_current->size()) < 0) {
        // Nothing more can be done in a signal handler.
      }
      ::close(fd);
    }
    const char note[] = "fuzz_driver: fatal signal; input written to ./crash-driver-*\n";
    if (::write(STDERR_FILENO, note, sizeof note - 1) < 0) {
      // As above.
    }
  }
  std::signal(signal, SIG_DFL);
  std::raise(signal);
}

Bytes readFile(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return Bytes(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// Text fragments and byte values that tend to reach edge cases of parsers and validators.
const std::vector<std::string>& interestingTokens() {
  static const std::vector<std::string> tokens = {
      "0", "-1", "1e308", "-1e308", "1e-320", "NaN", "\"NaN\"", "\"Infinity\"", "\"-Infinity\"",
      "2147483648", "-2147483649", "18446744073709551616", "null", "true", "[]", "{}", "[", "{",
      "]", "}", "\"", ",", ":", "\\u0000", "\"\\ud800\"", "1.5", "\"x\""};
  return tokens;
}

class Mutator {
 public:
  Mutator(std::uint32_t seed, const std::vector<Bytes>& corpus) : rng_(seed), corpus_(corpus) {}

  Bytes next() {
    Bytes data = corpus_[below(corpus_.size())];
    const std::size_t steps = 1 + below(4);
    for (std::size_t s = 0; s < steps; ++s) mutate(data);
    return data;
  }

 private:
  std::size_t below(std::size_t n) { return n == 0 ? 0 : rng_() % n; }

  void mutate(Bytes& data) {
    static constexpr std::uint8_t kValues[] = {0x00, 0x01, 0x7f, 0x80, 0xff, '-', '9', '.', 'e'};
    const std::size_t at = below(data.size() + 1);
    switch (below(7)) {
      case 0:  // flip a bit
        if (!data.empty()) data[below(data.size())] ^= std::uint8_t(1u << below(8));
        break;
      case 1:  // insert a byte
        data.insert(data.begin() + static_cast<std::ptrdiff_t>(at),
                    kValues[below(sizeof kValues)]);
        break;
      case 2: {  // delete a run of bytes
        const std::size_t n = std::min(data.size() - std::min(at, data.size()), 1 + below(8));
        data.erase(data.begin() + static_cast<std::ptrdiff_t>(std::min(at, data.size())),
                   data.begin() + static_cast<std::ptrdiff_t>(std::min(at + n, data.size())));
        break;
      }
      case 3: {  // splice: our head, another input's tail
        const Bytes& other = corpus_[below(corpus_.size())];
        const std::size_t from = below(other.size() + 1);
        data.resize(at);
        data.insert(data.end(), other.begin() + static_cast<std::ptrdiff_t>(from), other.end());
        break;
      }
      case 4: {  // insert an interesting token
        const std::string& token = interestingTokens()[below(interestingTokens().size())];
        data.insert(data.begin() + static_cast<std::ptrdiff_t>(at), token.begin(), token.end());
        break;
      }
      case 5:  // truncate
        data.resize(at);
        break;
      default: {  // duplicate a chunk (grows arrays and repeated fields)
        if (data.empty()) break;
        const std::size_t begin = below(data.size());
        const std::size_t end = std::min(data.size(), begin + 1 + below(256));
        const Bytes chunk(data.begin() + static_cast<std::ptrdiff_t>(begin),
                          data.begin() + static_cast<std::ptrdiff_t>(end));
        data.insert(data.begin() + static_cast<std::ptrdiff_t>(at), chunk.begin(), chunk.end());
        break;
      }
    }
  }

  std::mt19937 rng_;
  const std::vector<Bytes>& corpus_;
};

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || argc > 4) {
    std::fprintf(stderr, "usage: %s CORPUS_DIR [MUTATIONS=2000] [SEED=1]\n", argv[0]);
    return 2;
  }
  const long mutations = argc > 2 ? std::strtol(argv[2], nullptr, 10) : 2000;
  const auto seed = static_cast<std::uint32_t>(argc > 3 ? std::strtoul(argv[3], nullptr, 10) : 1);

  std::vector<std::filesystem::path> files;
  for (const auto& entry : std::filesystem::directory_iterator(argv[1])) {
    if (entry.is_regular_file()) files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  std::vector<Bytes> corpus;
  for (const auto& file : files) corpus.push_back(readFile(file));
  if (corpus.empty()) {
    std::fprintf(stderr, "%s: no seed files in %s\n", argv[0], argv[1]);
    return 2;
  }

  for (const int s : {SIGSEGV, SIGABRT, SIGBUS, SIGFPE, SIGILL}) std::signal(s, onFatalSignal);
  const auto run = [](const Bytes& input, long index) {
    std::snprintf(g_crash_path, sizeof g_crash_path, "crash-driver-%ld", index);
    g_current = &input;
    LLVMFuzzerTestOneInput(input.data(), input.size());
    g_current = nullptr;
  };

  const auto start = std::chrono::steady_clock::now();
  double slowest = 0.0;
  long executions = 0;
  Mutator mutator(seed, corpus);
  for (long i = 0; i < static_cast<long>(corpus.size()) + mutations; ++i) {
    const Bytes input = i < static_cast<long>(corpus.size()) ? corpus[static_cast<std::size_t>(i)]
                                                            : mutator.next();
    const auto before = std::chrono::steady_clock::now();
    run(input, i);
    slowest = std::max(
        slowest, std::chrono::duration<double>(std::chrono::steady_clock::now() - before).count());
    ++executions;
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("%s: %ld executions (%zu seeds, %ld mutations, seed %u) in %.2f s: %.0f exec/s, "
              "slowest input %.3f s\n",
              argv[0], executions, corpus.size(), mutations, seed, seconds,
              executions / std::max(seconds, 1e-9), slowest);
  return 0;
}
