#include <zstd.h>

#include <cstring>
#include <fstream>
#include <vector>

#include "autogdm/formats/atomic_file.hpp"
#include "autogdm/formats/error.hpp"
#include "autogdm/formats/sha256.hpp"
#include "dataset.hpp"
#include "dataset_files.hpp"

namespace autogdm {
namespace fs = std::filesystem;
namespace {

// A POSIX ustar archive written through a zstd stream.
class TarZstdWriter {
 public:
  TarZstdWriter(const fs::path& path, int level) : out_(path, std::ios::binary) {
    if (!out_) throw Error(path.string() + ": cannot write");
    cctx_ = ZSTD_createCCtx();
    ZSTD_CCtx_setParameter(cctx_, ZSTD_c_compressionLevel, level);
    ZSTD_CCtx_setParameter(cctx_, ZSTD_c_checksumFlag, 1);
  }
  ~TarZstdWriter() { ZSTD_freeCCtx(cctx_); }

  // Streams `source` into the archive as `name`, in 1 MiB pieces. Sizes past ustar's 11 octal
  // digits (8 GiB and more) are written in GNU tar's base-256 form, which GNU tar, bsdtar and
  // Python's tarfile read. A file that changes size while it is read is refused.
  void add_file(const fs::path& source, const std::string& name) {
    std::ifstream in(source, std::ios::binary);
    if (!in) throw Error(source.string() + ": cannot read");
    std::error_code ec;
    const uint64_t size = fs::file_size(source, ec);
    if (ec) throw Error(source.string() + ": cannot read its size: " + ec.message());
    char header[512] = {};
    std::string prefix, base = name;
    if (base.size() > 100) {
      size_t cut = name.rfind('/', 155);
      if (cut == std::string::npos || name.size() - cut - 1 > 100)
        throw Error(name + ": path too long for a ustar archive");
      prefix = name.substr(0, cut);
      base = name.substr(cut + 1);
    }
    std::memcpy(header, base.data(), base.size());
    // Zero-padded octal in width - 1 digits and a NUL, as ustar wants.
    auto octal = [&](size_t at, size_t width, uint64_t value) {
      for (size_t d = width - 1; d-- > 0; value >>= 3) header[at + d] = char('0' + (value & 7));
      header[at + width - 1] = '\0';
    };
    octal(100, 8, 0644);
    octal(108, 8, 0);
    octal(116, 8, 0);
    if (size < (uint64_t(1) << 33)) {
      octal(124, 12, size);
    } else {
      header[124] = char(0x80);  // base-256: the flag, then the size big-endian in 11 bytes
      uint64_t v = size;
      for (int d = 11; d >= 1; --d, v >>= 8) header[124 + d] = char(v & 0xff);
    }
    auto mtime = std::chrono::duration_cast<std::chrono::seconds>(
                     fs::last_write_time(source).time_since_epoch() -
                     (fs::file_time_type::clock::now().time_since_epoch() -
                      std::chrono::system_clock::now().time_since_epoch()))
                     .count();
    octal(136, 12, uint64_t(std::max<long long>(0, mtime)));
    header[156] = '0';
    std::memcpy(header + 257, "ustar", 6);
    std::memcpy(header + 263, "00", 2);
    std::memcpy(header + 345, prefix.data(), prefix.size());
    std::memset(header + 148, ' ', 8);
    unsigned sum = 0;
    for (unsigned char c : header) sum += c;
    octal(148, 7, sum);  // six digits, a NUL, then the space already there

    write(header, 512);
    std::vector<char> piece(size_t(1) << 20);
    uint64_t copied = 0;
    while (copied < size) {
      in.read(piece.data(), std::streamsize(std::min<uint64_t>(piece.size(), size - copied)));
      std::streamsize got = in.gcount();
      if (got <= 0) break;
      write(piece.data(), size_t(got));
      copied += uint64_t(got);
    }
    if (copied != size || in.peek() != std::char_traits<char>::eof())
      throw Error(source.string() + ": changed while it was archived (" + std::to_string(copied) +
                  " of " + std::to_string(size) + " bytes)");
    static const char zeros[512] = {};
    if (size % 512) write(zeros, size_t(512 - size % 512));
  }

  void finish() {
    static const char zeros[1024] = {};
    write(zeros, 1024);
    flush(ZSTD_e_end);
    out_.close();
    if (!out_) throw Error("cannot finish the archive");
  }

 private:
  void write(const char* data, size_t size) {
    ZSTD_inBuffer in{data, size, 0};
    while (in.pos < in.size) step(in, ZSTD_e_continue);
  }
  void flush(ZSTD_EndDirective mode) {
    ZSTD_inBuffer in{nullptr, 0, 0};
    while (step(in, mode) != 0) {
    }
  }
  size_t step(ZSTD_inBuffer& in, ZSTD_EndDirective mode) {
    std::vector<char> buffer(ZSTD_CStreamOutSize());
    ZSTD_outBuffer out{buffer.data(), buffer.size(), 0};
    size_t left = ZSTD_compressStream2(cctx_, &out, &in, mode);
    if (ZSTD_isError(left)) throw Error(std::string("zstd: ") + ZSTD_getErrorName(left));
    out_.write(buffer.data(), std::streamsize(out.pos));
    return left;
  }
  std::ofstream out_;
  ZSTD_CCtx* cctx_;
};

}  // namespace

void write_tar_zstd(const fs::path& archive,
                    const std::vector<std::pair<fs::path, std::string>>& files, int level) {
  TarZstdWriter tar(archive, level);
  for (const auto& [source, name] : files) tar.add_file(source, name);
  tar.finish();
}

fs::path publish_dataset(const fs::path& dir, const fs::path& archive_dir) {
  std::vector<std::string> problems = verify_dataset(dir);
  if (!problems.empty()) {
    throw Error(dir.string() + ": does not verify (" + std::to_string(problems.size()) +
                " problems, first: " + problems.front() + "); run autogdm dataset verify");
  }
  Json m = read_json_file(dir / kManifestFile);
  std::string name = fs::absolute(dir).lexically_normal().filename().string();
  fs::create_directories(archive_dir);
  fs::path archive = archive_dir / (name + ".tar.zst");
  fs::path partial = archive_dir / (name + ".tar.zst.part");
  {
    TarZstdWriter tar(partial, 10);
    for (const char* top : {"dataset.json", "manifest.json", "README.md", "contact_sheet.png"})
      if (fs::exists(dir / top)) tar.add_file(dir / top, name + "/" + top);
    for (const Json& e : m["environments"]) {
      std::string env = e["name"];
      if (fs::exists(dir / "configs" / (env + ".yaml")))
        tar.add_file(dir / "configs" / (env + ".yaml"), name + "/configs/" + env + ".yaml");
      if (e["status"] != "done") continue;
      for (const auto& [rel, sha] : e["files"].items())
        tar.add_file(dir / env / rel, name + "/" + env + "/" + rel);
    }
    tar.finish();
  }
  fsync_file(partial);
  durable_rename(partial, archive);
  write_file_atomic(archive_dir / (name + ".tar.zst.sha256"),
                    sha256_file_hex(archive) + "  " + archive.filename().string() + "\n");
  fs::copy_file(dir / "README.md", archive_dir / (name + ".README.md"),
                fs::copy_options::overwrite_existing);
  return archive;
}

}  // namespace autogdm
