#pragma once
/// The bytes of an item's result for distributed_for(): doubles, integers,
/// strings and vectors of them, copied bit for bit (a result read on another
/// rank has the bits it was computed with; both ends are the same binary on
/// the same architecture).
#include <cstdint>
#include <cstring>
#include <optional>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

namespace qcd {

class ByteWriter {
 public:
  template <class T>
  ByteWriter& put(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    bytes_.append(reinterpret_cast<const char*>(&v), sizeof v);
    return *this;
  }
  ByteWriter& put(const std::string& s) {
    put(std::uint64_t(s.size()));
    bytes_ += s;
    return *this;
  }
  template <class T>
  ByteWriter& put(const std::vector<T>& v) {
    put(std::uint64_t(v.size()));
    for (const T& x : v) put(x);
    return *this;
  }
  template <class T>
  ByteWriter& put(const std::optional<T>& v) {
    put(char(v.has_value()));
    if (v) put(*v);
    return *this;
  }
  std::string take() { return std::move(bytes_); }

 private:
  std::string bytes_;
};

class ByteReader {
 public:
  /// Reads `bytes`, which must outlive the reader: it keeps a reference.
  explicit ByteReader(const std::string& bytes) : bytes_(bytes) {}
  /// A temporary would dangle (issue 40: ASan's stack-use-after-scope in need()): refused at compile time.
  explicit ByteReader(std::string&&) = delete;
  template <class T>
  void get(T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    need(sizeof v);
    std::memcpy(&v, bytes_.data() + at_, sizeof v);
    at_ += sizeof v;
  }
  void get(std::string& s) {
    std::uint64_t n = 0;
    get(n);
    need(n);
    s.assign(bytes_, at_, n);
    at_ += n;
  }
  template <class T>
  void get(std::vector<T>& v) {
    std::uint64_t n = 0;
    get(n);
    v.resize(n);
    for (T& x : v) get(x);
  }
  template <class T>
  void get(std::optional<T>& v) {
    char has = 0;
    get(has);
    if (!has) {
      v.reset();
      return;
    }
    T x{};
    get(x);
    v = std::move(x);
  }
  template <class T>
  T get() {
    T v{};
    get(v);
    return v;
  }
  bool done() const { return at_ == bytes_.size(); }

 private:
  void need(std::size_t n) const {
    if (at_ + n > bytes_.size()) throw std::runtime_error("distributed result: truncated bytes");
  }
  const std::string& bytes_;
  std::size_t at_ = 0;
};

}  // namespace qcd
