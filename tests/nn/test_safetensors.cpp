// safetensors: bitwise roundtrip, the on-disk layout byte by byte, and every
// refused file naming the file and the tensor without touching the parameters.
#include <aerograd/nn/safetensors.hpp>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <limits>
#include <string>
#include <sys/stat.h>
#include <unistd.h>

namespace {

using ag::Mat;
using ag::Parameter;
namespace fs = std::filesystem;

// One file per test (and process), so parallel test runs do not collide.
fs::path temp_file(const std::string& stem) {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  return fs::path(::testing::TempDir()) /
         (stem + "_" + info->name() + "_" + std::to_string(::getpid()) + ".safetensors");
}

std::string read_bytes(const fs::path& f) {
  std::ifstream in(f, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

void write_bytes(const fs::path& f, const std::string& bytes) {
  std::ofstream out(f, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

template <class T>
Mat<T> counting(Eigen::Index r, Eigen::Index c, T start) {
  Mat<T> m(r, c);
  for (Eigen::Index i = 0; i < r; ++i)
    for (Eigen::Index j = 0; j < c; ++j) m(i, j) = start + static_cast<T>(i * c + j);
  return m;
}

// The message of the std::runtime_error `f` throws ("" if it throws nothing).
template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

TEST(Safetensors, RoundtripIsBitwiseForFloatAndDoubleWithMetadata) {
  const fs::path file = temp_file("roundtrip");
  Parameter<float> a("layer.weight", Mat<float>::Random(5, 3)), b("layer.bias", Mat<float>::Random(1, 3));
  a.value(0, 0) = std::numeric_limits<float>::denorm_min();
  a.value(1, 2) = -0.0f;
  ag::nn::save_safetensors<float>(file, {&a, &b}, {{"agent", "sac"}, {"step", "1200"}});
  EXPECT_FALSE(fs::exists(fs::path(file.string() + ".tmp")));

  Parameter<float> a2("layer.weight", Mat<float>::Zero(5, 3)), b2("layer.bias", Mat<float>::Zero(1, 3));
  ag::nn::load_safetensors<float>(file, {&b2, &a2});  // order does not matter, names do
  EXPECT_EQ(std::memcmp(a.value.data(), a2.value.data(), sizeof(float) * 15), 0);
  EXPECT_EQ(std::memcmp(b.value.data(), b2.value.data(), sizeof(float) * 3), 0);
  EXPECT_EQ(a2.version, 1u);
  EXPECT_EQ(b2.version, 1u);
  const auto meta = ag::nn::read_safetensors_metadata(file);
  EXPECT_EQ(meta, (std::map<std::string, std::string>{{"agent", "sac"}, {"step", "1200"}}));

  Parameter<double> d("q", Mat<double>::Random(4, 7)), d2("q", Mat<double>::Zero(4, 7));
  ag::nn::save_safetensors<double>(file, {&d});  // overwrites the float file
  ag::nn::load_safetensors<double>(file, {&d2});
  EXPECT_EQ(std::memcmp(d.value.data(), d2.value.data(), sizeof(double) * 28), 0);
  EXPECT_TRUE(ag::nn::read_safetensors_metadata(file).empty());
  fs::remove(file);
}

TEST(Safetensors, LayoutByteByByte) {
  const fs::path file = temp_file("layout");
  // [[1 2 3] [4 5 6]] as a 2x3 matrix; Eigen stores it 1 4 2 5 3 6.
  Parameter<float> w("w", counting<float>(2, 3, 1.0f));
  Parameter<float> b("b", counting<float>(1, 2, 7.0f));
  ag::nn::save_safetensors<float>(file, {&w, &b}, {{"k", "v"}});
  const std::string bytes = read_bytes(file);

  ASSERT_GE(bytes.size(), 8u);
  std::uint64_t n = 0;
  for (int i = 7; i >= 0; --i) n = (n << 8) | static_cast<unsigned char>(bytes[static_cast<std::size_t>(i)]);
  // Header padded to 8 bytes; then 6 + 2 floats of data exactly.
  EXPECT_EQ(n % 8, 0u);
  ASSERT_EQ(bytes.size(), 8 + n + 8 * 4);
  const std::string header = bytes.substr(8, n);
  EXPECT_EQ(header.front(), '{');
  EXPECT_EQ(header.find_last_not_of(' '), header.rfind('}'));  // only spaces pad it

  const auto j = nlohmann::json::parse(header);
  EXPECT_EQ(j.size(), 3u);  // w, b, __metadata__
  EXPECT_EQ(j["w"]["dtype"], "F32");
  EXPECT_EQ(j["w"]["shape"], nlohmann::json({2, 3}));
  EXPECT_EQ(j["w"]["data_offsets"], nlohmann::json({0, 24}));
  EXPECT_EQ(j["b"]["dtype"], "F32");
  EXPECT_EQ(j["b"]["shape"], nlohmann::json({1, 2}));
  EXPECT_EQ(j["b"]["data_offsets"], nlohmann::json({24, 32}));
  EXPECT_EQ(j["__metadata__"], nlohmann::json({{"k", "v"}}));

  // Row-major little-endian data: 1 2 3 4 5 6, then 7 8.
  const float expected[8] = {1, 2, 3, 4, 5, 6, 7, 8};
  unsigned char expected_bytes[32];
  for (int i = 0; i < 8; ++i) {
    std::uint32_t bits;
    std::memcpy(&bits, &expected[i], 4);
    for (int k = 0; k < 4; ++k) expected_bytes[4 * i + k] = static_cast<unsigned char>(bits >> (8 * k));
  }
  EXPECT_EQ(std::memcmp(bytes.data() + 8 + n, expected_bytes, 32), 0);
  fs::remove(file);
}

class SafetensorsErrors : public ::testing::Test {
 protected:
  void SetUp() override {
    file = temp_file("errors");
    ag::nn::save_safetensors<float>(file, {&weight, &bias});
  }
  void TearDown() override { fs::remove(file); }

  // Loads into fresh copies of `weight` and `bias` (plus `extra`), checks they were left
  // untouched, and returns the error.
  std::string failed_load(std::vector<Parameter<float>*> params) {
    std::vector<Mat<float>> before;
    for (auto* p : params) before.push_back(p->value);
    const std::string msg = error_of([&] { ag::nn::load_safetensors<float>(file, params); });
    for (std::size_t i = 0; i < params.size(); ++i) {
      EXPECT_EQ(params[i]->value, before[i]) << params[i]->name << " changed by a failed load";
      EXPECT_EQ(params[i]->version, 0u) << params[i]->name;
    }
    EXPECT_NE(msg.find(file.string()), std::string::npos) << "no file name in: " << msg;
    return msg;
  }

  fs::path file;
  Parameter<float> weight{"net.weight", counting<float>(16, 128, 0.5f)};
  Parameter<float> bias{"net.bias", counting<float>(1, 128, -3.0f)};
  Parameter<float> target_weight{"net.weight", Mat<float>::Constant(16, 128, 9.0f)};
  Parameter<float> target_bias{"net.bias", Mat<float>::Constant(1, 128, 9.0f)};
};

TEST_F(SafetensorsErrors, MissingName) {
  Parameter<float> other("net.gain", Mat<float>::Zero(1, 128));
  const std::string msg = failed_load({&target_weight, &other});
  EXPECT_NE(msg.find("'net.gain'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("missing"), std::string::npos) << msg;
}

TEST_F(SafetensorsErrors, WrongShapeSaysBoth) {
  Parameter<float> transposed("net.weight", Mat<float>::Zero(128, 16));
  const std::string msg = failed_load({&target_bias, &transposed});
  EXPECT_NE(msg.find("'net.weight'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("expected 128x16, file has 16x128"), std::string::npos) << msg;
  // The bias came first and was valid; it must still be untouched (checked in failed_load).
}

TEST_F(SafetensorsErrors, WrongDtype) {
  Parameter<double> as_double("net.bias", Mat<double>::Zero(1, 128));
  const std::string msg = error_of([&] { ag::nn::load_safetensors<double>(file, {&as_double}); });
  EXPECT_NE(msg.find(file.string()), std::string::npos) << msg;
  EXPECT_NE(msg.find("'net.bias'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("expected F64, file has F32"), std::string::npos) << msg;
  EXPECT_TRUE(as_double.value.isZero(0));
}

TEST_F(SafetensorsErrors, TruncatedData) {
  std::string bytes = read_bytes(file);
  bytes.resize(bytes.size() - 4);  // the last tensor's last float is gone
  write_bytes(file, bytes);
  const std::string msg = failed_load({&target_weight, &target_bias});
  EXPECT_NE(msg.find("truncated"), std::string::npos) << msg;
  // Saved in the order weight, bias: the bias is the one cut short.
  EXPECT_NE(msg.find("'net.bias'"), std::string::npos) << msg;
}

TEST_F(SafetensorsErrors, GarbageHeader) {
  std::string bytes = read_bytes(file);
  bytes.replace(8, 5, "{!!!!");  // breaks the JSON, keeps the length
  write_bytes(file, bytes);
  const std::string msg = failed_load({&target_weight, &target_bias});
  EXPECT_NE(msg.find("JSON"), std::string::npos) << msg;
  EXPECT_FALSE(error_of([&] { ag::nn::read_safetensors_metadata(file); }).empty());
}

// A header written by hand: length, JSON padded to 8 bytes, the data.
static std::string safetensors_image(std::string header, const std::string& data) {
  header.append((8 - header.size() % 8) % 8, ' ');
  std::string bytes(8, '\0');
  const std::uint64_t n = header.size();
  std::memcpy(bytes.data(), &n, 8);
  return bytes + header + data;
}

TEST_F(SafetensorsErrors, DeeplyNestedHeaderIsRefusedNamingTheDepth) {
  // 100,000 levels would overflow a recursive reader's stack; 17 already is
  // deeper than any header this library writes.
  for (int depth : {17, 100000}) {
    const std::string header = R"({"__metadata__":{"a":)" + std::string(depth, '[') + std::string(depth, ']') + "}}";
    write_bytes(file, safetensors_image(header, ""));
    const std::string msg = failed_load({&target_weight});
    EXPECT_NE(msg.find(file.string()), std::string::npos) << msg;
    EXPECT_NE(msg.find("nested deeper than 16 levels"), std::string::npos) << depth << ": " << msg;
    EXPECT_NE(error_of([&] { ag::nn::read_safetensors_metadata(file); }).find("nested deeper"), std::string::npos);
  }
}

TEST_F(SafetensorsErrors, HeaderGivingATensorTwiceIsRefused) {
  // nlohmann-json would keep the second entry of the two without a word.
  const std::string entry = R"({"dtype":"F32","shape":[1,128],"data_offsets":[0,512]})";
  write_bytes(file, safetensors_image(R"({"net.bias":)" + entry + R"(,"net.bias":)" + entry + "}", std::string(512, '\0')));
  const std::string msg = failed_load({&target_bias});
  EXPECT_NE(msg.find("key 'net.bias' appears twice"), std::string::npos) << msg;
}

TEST_F(SafetensorsErrors, HeaderLengthBeyondTheFile) {
  std::string bytes = read_bytes(file);
  const std::uint64_t huge = bytes.size();  // more than the bytes after the length field
  std::memcpy(bytes.data(), &huge, 8);
  write_bytes(file, bytes);
  const std::string msg = failed_load({&target_weight});
  EXPECT_NE(msg.find("header length " + std::to_string(huge)), std::string::npos) << msg;
  EXPECT_NE(msg.find("beyond the file"), std::string::npos) << msg;
}

TEST_F(SafetensorsErrors, ShorterThanTheLengthField) {
  write_bytes(file, "abc");
  EXPECT_FALSE(failed_load({&target_weight}).empty());
}

TEST_F(SafetensorsErrors, NonFiniteValuesRefused) {
  bias.value(0, 5) = std::numeric_limits<float>::quiet_NaN();
  ag::nn::save_safetensors<float>(file, {&weight, &bias});
  const std::string msg = failed_load({&target_weight, &target_bias});
  EXPECT_NE(msg.find("'net.bias'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("non-finite"), std::string::npos) << msg;
  EXPECT_NE(msg.find("(0, 5)"), std::string::npos) << msg;
}

TEST_F(SafetensorsErrors, MissingFile) {
  fs::remove(file);
  EXPECT_FALSE(failed_load({&target_weight}).empty());
}

TEST(Safetensors, SaveRefusesDuplicateAndReservedNames) {
  const fs::path file = temp_file("dup");
  Parameter<float> a("x", Mat<float>::Zero(1, 1)), b("x", Mat<float>::Zero(2, 1)), m("__metadata__", Mat<float>::Zero(1, 1));
  EXPECT_THROW(ag::nn::save_safetensors<float>(file, {&a, &b}), std::invalid_argument);
  EXPECT_THROW(ag::nn::save_safetensors<float>(file, {&m}), std::invalid_argument);
  EXPECT_FALSE(fs::exists(file));
  EXPECT_THROW(ag::nn::save_safetensors<float>(fs::path("no_such_dir_for_safetensors") / "f.safetensors", {&a}),
               std::runtime_error);
}


// The bound a run passes: the file save_safetensors writes for these
// parameters fits under max_safetensors_bytes; a larger file is refused
// before it is read, and a header longer than the format's 100 MB limit is
// refused from its length field alone.
TEST(Safetensors, LoadRefusesFilesBeyondTheBoundAndHugeHeaders) {
  const fs::path file = temp_file("bound");
  Parameter<float> w("w", counting<float>(3, 4, 0.5f)), target("w", Mat<float>::Zero(3, 4));
  ag::nn::save_safetensors<float>(file, {&w});
  const std::uintmax_t bound = ag::nn::max_safetensors_bytes<float>({&target});
  EXPECT_EQ(bound, 8 + ag::nn::kMaxSafetensorsHeaderBytes + 12 * sizeof(float));
  ag::nn::load_safetensors<float>(file, {&target}, bound);
  EXPECT_EQ(target.value, w.value);

  target.value.setZero();
  const std::uintmax_t size = fs::file_size(file);
  const std::string msg = error_of([&] { ag::nn::load_safetensors<float>(file, {&target}, size - 1); });
  EXPECT_NE(msg.find(std::to_string(size) + " bytes, more than the " + std::to_string(size - 1)), std::string::npos)
      << msg;
  EXPECT_TRUE(target.value.isZero()) << "a refused load changed the parameter";

  const std::uint64_t huge = ag::nn::kMaxSafetensorsHeaderBytes + 1;
  std::string bytes(reinterpret_cast<const char*>(&huge), 8);
  bytes += "{}";
  const std::string header_msg =
      error_of([&] { ag::nn::load_safetensors_from_bytes<float>(bytes, "huge.safetensors", {&target}); });
  EXPECT_NE(header_msg.find("header length 100000001 is more than the 100000000"), std::string::npos) << header_msg;
  write_bytes(file, bytes);
  const std::string meta_msg = error_of([&] { ag::nn::read_safetensors_metadata(file); });
  EXPECT_NE(meta_msg.find("header length 100000001"), std::string::npos) << meta_msg;
  fs::remove(file);
}

TEST(Safetensors, MetadataOfADirectoryOrAFifoIsRefusedNotWaitedFor) {
  const fs::path dir = temp_file("dir");
  fs::create_directories(dir);
  EXPECT_NE(error_of([&] { ag::nn::read_safetensors_metadata(dir); }).find("is a directory"), std::string::npos);
  const fs::path fifo = dir / "fifo";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_NE(error_of([&] { ag::nn::read_safetensors_metadata(fifo); }).find("is not a regular file"),
            std::string::npos);
  Parameter<float> target("w", Mat<float>::Zero(1, 1));
  EXPECT_NE(error_of([&] { ag::nn::load_safetensors<float>(fifo, {&target}); }).find("is not a regular file"),
            std::string::npos);
  fs::remove_all(dir);
}

}  // namespace
