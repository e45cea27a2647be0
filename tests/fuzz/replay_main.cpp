// Replays the given files and every file under the given directories through LLVMFuzzerTestOneInput: the committed
// corpus as a deterministic test of the unit tier (an input that crashes fails the test).
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

int main(int argc, char** argv) {
  std::size_t replayed = 0;
  auto replay = [&](const std::filesystem::path& file) {
    std::ifstream in(file, std::ios::binary);
    const std::string bytes{std::istreambuf_iterator<char>(in), {}};
    LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
    ++replayed;
  };
  for (int k = 1; k < argc; ++k) {
    if (std::filesystem::is_regular_file(argv[k])) {
      replay(argv[k]);
      continue;
    }
    if (!std::filesystem::is_directory(argv[k])) {
      std::fprintf(stderr, "replay: %s is neither a file nor a directory\n", argv[k]);
      return 2;
    }
    for (const auto& entry : std::filesystem::recursive_directory_iterator(argv[k]))
      if (entry.is_regular_file()) replay(entry.path());
  }
  std::printf("replayed %zu inputs\n", replayed);
  return replayed > 0 ? 0 : 1;
}
