// NumPy .npy reading and writing. The header is a Python dict literal such as
//   {'descr': '<f2', 'fortran_order': False, 'shape': (785, 880), }
// parsed here by a small strict tokenizer (no general Python evaluation).
#include "formats/npy.h"

#include <bit>
#include <cstring>
#include <limits>
#include <optional>

#include "core/error.h"
#include "core/files.h"
#include "formats/feather.h"

namespace tbv::npy {

namespace {

static_assert(std::endian::native == std::endian::little, "npy.cpp assumes a little-endian host");

constexpr std::string_view kMagic = "\x93NUMPY";
constexpr std::size_t kAlign = 64;         // current NumPy aligns the data start to 64 bytes
constexpr std::size_t kGrowthDigits = 21;  // NumPy leaves room for the first axis to grow
constexpr std::size_t kMaxDims = 32;       // NumPy's own limit

struct Header {
  std::string descr;
  bool fortran_order = false;
  std::vector<std::size_t> shape;
};

// A cursor over the header text; every failure names the file.
class HeaderParser {
 public:
  HeaderParser(std::string_view text, const std::string& where) : text_(text), where_(where) {}

  Header parse() {
    Header header;
    bool have_descr = false, have_order = false, have_shape = false;
    expect('{');
    while (true) {
      skip_space();
      if (peek() == '}') break;
      const std::string key = parse_string();
      expect(':');
      if (key == "descr") {
        header.descr = parse_string();
        if (have_descr) duplicate(key);
        have_descr = true;
      } else if (key == "fortran_order") {
        header.fortran_order = parse_bool();
        if (have_order) duplicate(key);
        have_order = true;
      } else if (key == "shape") {
        header.shape = parse_shape();
        if (have_shape) duplicate(key);
        have_shape = true;
      } else {
        fail(where_, "npy header has an unexpected key '{}'", key);
      }
      skip_space();
      if (peek() == ',') {
        ++pos_;
        continue;
      }
      if (peek() != '}') fail(where_, "npy header: expected ',' or '}}' at offset {}", pos_);
    }
    ++pos_;  // '}'
    skip_space();
    if (pos_ != text_.size()) fail(where_, "npy header has trailing text after the dict");
    if (!have_descr || !have_order || !have_shape)
      fail(where_, "npy header lacks one of 'descr', 'fortran_order', 'shape'");
    return header;
  }

 private:
  [[noreturn]] void duplicate(const std::string& key) { fail(where_, "npy header repeats key '{}'", key); }

  char peek() const { return pos_ < text_.size() ? text_[pos_] : '\0'; }
  void skip_space() {
    while (pos_ < text_.size() &&
           (text_[pos_] == ' ' || text_[pos_] == '\n' || text_[pos_] == '\t' || text_[pos_] == '\r'))
      ++pos_;
  }
  void expect(char c) {
    skip_space();
    if (peek() != c) fail(where_, "npy header: expected '{}' at offset {}", c, pos_);
    ++pos_;
  }
  std::string parse_string() {
    skip_space();
    const char quote = peek();
    if (quote != '\'' && quote != '"')
      fail(where_, "npy header: expected a quoted string at offset {}", pos_);
    const std::size_t end = text_.find(quote, pos_ + 1);
    if (end == std::string_view::npos) fail(where_, "npy header: unterminated string");
    std::string value(text_.substr(pos_ + 1, end - pos_ - 1));
    pos_ = end + 1;
    return value;
  }
  bool parse_bool() {
    skip_space();
    if (text_.substr(pos_, 4) == "True") {
      pos_ += 4;
      return true;
    }
    if (text_.substr(pos_, 5) == "False") {
      pos_ += 5;
      return false;
    }
    fail(where_, "npy header: 'fortran_order' must be True or False");
  }
  std::size_t parse_dimension() {
    skip_space();
    std::size_t value = 0;
    const std::size_t start = pos_;
    while (pos_ < text_.size() && text_[pos_] >= '0' && text_[pos_] <= '9') {
      const auto digit = static_cast<std::size_t>(text_[pos_] - '0');
      if (value > (std::numeric_limits<std::size_t>::max() - digit) / 10)
        fail(where_, "npy header: shape dimension too large");
      value = value * 10 + digit;
      ++pos_;
    }
    if (pos_ == start)
      fail(where_, "npy header: bad shape (expected a non-negative integer at offset {})", start);
    // Python 2 era files may write long integers as 785L.
    if (peek() == 'L') ++pos_;
    return value;
  }
  std::vector<std::size_t> parse_shape() {
    expect('(');
    std::vector<std::size_t> shape;
    while (true) {
      skip_space();
      if (peek() == ')') break;
      shape.push_back(parse_dimension());
      if (shape.size() > kMaxDims) fail(where_, "npy header: shape has more than {} dimensions", kMaxDims);
      skip_space();
      if (peek() == ',') {
        ++pos_;
        continue;
      }
      if (peek() != ')') fail(where_, "npy header: bad shape (expected ',' or ')' at offset {})", pos_);
    }
    ++pos_;
    return shape;
  }

  std::string_view text_;
  const std::string& where_;
  std::size_t pos_ = 0;
};

std::uint32_t read_le(std::string_view bytes, std::size_t offset, std::size_t width) {
  std::uint32_t value = 0;
  for (std::size_t i = 0; i < width; ++i)
    value |= static_cast<std::uint32_t>(static_cast<unsigned char>(bytes[offset + i])) << (8 * i);
  return value;
}

DType dtype_from_descr(const std::string& descr, const std::string& where) {
  if (descr == "<f2") return DType::Float16;
  if (descr == "<f4") return DType::Float32;
  if (descr == "<f8") return DType::Float64;
  if (!descr.empty() && descr[0] == '>')
    fail(where, "npy dtype '{}' is big-endian (only little-endian is supported)", descr);
  fail(where, "npy dtype '{}' is not supported (expected '<f2', '<f4' or '<f8')", descr);
}

std::size_t item_size(DType dtype) {
  switch (dtype) {
    case DType::Float16: return 2;
    case DType::Float32: return 4;
    case DType::Float64: return 8;
  }
  return 0;
}

const char* descr_of(DType dtype) {
  switch (dtype) {
    case DType::Float16: return "<f2";
    case DType::Float32: return "<f4";
    case DType::Float64: return "<f8";
  }
  return "";
}

std::size_t element_count(const std::vector<std::size_t>& shape, const std::string& where) {
  std::size_t count = 1;
  for (std::size_t dim : shape) {
    if (dim != 0 && count > std::numeric_limits<std::size_t>::max() / dim)
      fail(where, "npy shape overflows the address space");
    count *= dim;
  }
  return count;
}

std::vector<float> decode_values(std::string_view data, DType dtype, std::size_t count) {
  std::vector<float> values(count);
  const char* p = data.data();
  for (std::size_t i = 0; i < count; ++i) {
    switch (dtype) {
      case DType::Float16: {
        std::uint16_t bits;
        std::memcpy(&bits, p + 2 * i, 2);
        values[i] = tbv::feather::half_to_float(bits);
        break;
      }
      case DType::Float32: std::memcpy(&values[i], p + 4 * i, 4); break;
      case DType::Float64: {
        double v;
        std::memcpy(&v, p + 8 * i, 8);
        values[i] = static_cast<float>(v);
        break;
      }
    }
  }
  return values;
}

// Python's repr of a tuple of ints: "()", "(5,)", "(785, 880)".
std::string shape_repr(const std::vector<std::size_t>& shape) {
  std::string out = "(";
  for (std::size_t i = 0; i < shape.size(); ++i) {
    if (i > 0) out += ", ";
    out += std::to_string(shape[i]);
  }
  if (shape.size() == 1) out += ",";
  return out + ")";
}

}  // namespace

Array read_bytes(std::string_view bytes, const std::string& where) {
  if (bytes.size() < 8 || bytes.substr(0, kMagic.size()) != kMagic)
    fail(where, "not an npy file (bad magic)");
  const auto major = static_cast<unsigned char>(bytes[6]);
  const auto minor = static_cast<unsigned char>(bytes[7]);
  if (major < 1 || major > 3 || minor != 0)
    fail(where, "npy format version {}.{} is not supported", major, minor);
  const std::size_t length_width = major == 1 ? 2 : 4;
  const std::size_t prefix = 8 + length_width;
  if (bytes.size() < prefix) fail(where, "npy file truncated inside the header length");
  const std::size_t header_len = read_le(bytes, 8, length_width);
  if (header_len > bytes.size() - prefix)
    fail(where, "npy header length {} runs past the end of the file ({} bytes)", header_len, bytes.size());

  const Header header = HeaderParser(bytes.substr(prefix, header_len), where).parse();
  if (header.fortran_order) fail(where, "npy array is in Fortran order (only C order is supported)");
  Array array;
  array.stored_dtype = dtype_from_descr(header.descr, where);
  array.shape = header.shape;

  const std::size_t count = element_count(array.shape, where);
  const std::size_t size = item_size(array.stored_dtype);
  const std::string_view data = bytes.substr(prefix + header_len);
  if (count > std::numeric_limits<std::size_t>::max() / size || data.size() != count * size)
    fail(where, "npy data has {} bytes but shape {} of '{}' needs {} x {}", data.size(),
         shape_repr(array.shape), header.descr, count, size);
  array.values = decode_values(data, array.stored_dtype, count);
  return array;
}

Array read_file(const std::filesystem::path& path) {
  const std::string bytes = tbv::read_file(path);
  return read_bytes(bytes, path.string());
}

std::string write_bytes(const Array& array, DType dtype) {
  const std::size_t count = element_count(array.shape, "npy::write_bytes");
  TBV_CHECK(count == array.values.size(), "npy::write_bytes", "shape {} holds {} values but the array has {}",
            shape_repr(array.shape), count, array.values.size());

  std::string header = fmt::format("{{'descr': '{}', 'fortran_order': False, 'shape': {}, }}",
                                   descr_of(dtype), shape_repr(array.shape));
  if (!array.shape.empty()) {
    const std::size_t first_digits = std::to_string(array.shape[0]).size();
    if (first_digits < kGrowthDigits) header.append(kGrowthDigits - first_digits, ' ');
  }
  constexpr std::size_t kPrefix = 10;  // magic, version, uint16 header length
  // Like NumPy: always at least one pad byte before the newline, so an aligned length gets 64.
  const std::size_t pad = kAlign - ((kPrefix + header.size() + 1) % kAlign);
  header.append(pad, ' ');
  header.push_back('\n');
  TBV_CHECK(header.size() <= 0xFFFF, "npy::write_bytes", "header of {} bytes is too long for format 1.0",
            header.size());

  std::string out;
  out.reserve(kPrefix + header.size() + count * item_size(dtype));
  out.append(kMagic);
  out.push_back('\x01');
  out.push_back('\x00');
  out.push_back(static_cast<char>(header.size() & 0xFF));
  out.push_back(static_cast<char>(header.size() >> 8));
  out += header;
  for (float v : array.values) {
    char buf[8];
    switch (dtype) {
      case DType::Float16: {
        const std::uint16_t bits = tbv::feather::float_to_half(v);
        std::memcpy(buf, &bits, 2);
        break;
      }
      case DType::Float32: std::memcpy(buf, &v, 4); break;
      case DType::Float64: {
        const double d = v;
        std::memcpy(buf, &d, 8);
        break;
      }
    }
    out.append(buf, item_size(dtype));
  }
  return out;
}

void write_file(const Array& array, DType dtype, const std::filesystem::path& path) {
  write_file_atomic(path, write_bytes(array, dtype));
}

}  // namespace tbv::npy
