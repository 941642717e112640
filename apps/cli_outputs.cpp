#include "cli_outputs.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <ostream>
#include <streambuf>

#include "starhorizon/error.hpp"

namespace starhorizon::cli {

namespace fs = std::filesystem;

namespace {

// What a path denotes, to tell whether two paths are one file.
struct FileId {
    bool exists = false;
    dev_t device = 0;
    ino_t inode = 0;
    bool null_device = false;
    std::string spelled;  // the path made absolute and normal, for files that do not exist yet
};

FileId identify(const std::string& path) {
    FileId id;
    struct stat st {};
    const int rc = path == "-" ? ::fstat(STDOUT_FILENO, &st) : ::stat(path.c_str(), &st);
    if (rc == 0) {
        id.exists = true;
        id.device = st.st_dev;
        id.inode = st.st_ino;
        id.null_device = S_ISCHR(st.st_mode) && major(st.st_rdev) == 1 && minor(st.st_rdev) == 3;
    }
    std::error_code ec;
    id.spelled = path == "-" ? std::string("<standard output>")
                             : fs::weakly_canonical(fs::absolute(path, ec), ec).string();
    return id;
}

bool same_file(const FileId& a, const FileId& b) {
    if (a.exists != b.exists) return false;
    return a.exists ? a.device == b.device && a.inode == b.inode : a.spelled == b.spelled;
}

std::string describe(const std::string& option, const std::string& path) {
    return path == "-" ? option + " - (standard output)" : option + " '" + path + "'";
}

// An ostream buffer over a file descriptor that remembers the errno of the write that failed,
// so that "cannot write" can say why.
class FdBuffer : public std::streambuf {
public:
    explicit FdBuffer(int fd) : fd_(fd), buffer_(1 << 16) {
        setp(buffer_.data(), buffer_.data() + buffer_.size());
    }
    FdBuffer(const FdBuffer&) = delete;
    FdBuffer& operator=(const FdBuffer&) = delete;
    ~FdBuffer() override = default;
    [[nodiscard]] int error() const { return error_; }

protected:
    int_type overflow(int_type c) override {
        if (!drain()) return traits_type::eof();
        if (!traits_type::eq_int_type(c, traits_type::eof())) {
            *pptr() = traits_type::to_char_type(c);
            pbump(1);
        }
        return traits_type::not_eof(c);
    }
    int sync() override { return drain() ? 0 : -1; }

private:
    bool drain() {
        const char* p = pbase();
        while (p < pptr()) {
            const ssize_t n = ::write(fd_, p, static_cast<std::size_t>(pptr() - p));
            if (n < 0) {
                if (errno == EINTR) continue;
                error_ = errno;
                return false;
            }
            p += n;
        }
        setp(buffer_.data(), buffer_.data() + buffer_.size());
        return true;
    }
    int fd_;
    std::vector<char> buffer_;
    int error_ = 0;
};

// Writes one output through a descriptor; "" on success, else the reason.
std::string write_to(int fd, const Outputs::Writer& writer) {
    FdBuffer buffer(fd);
    std::ostream out(&buffer);
    writer(out);
    out.flush();
    if (out) return "";
    return buffer.error() != 0 ? std::strerror(buffer.error()) : "the write failed";
}

// A file output in the making: its temporary file beside the destination, renamed at the end.
struct Pending {
    std::string option, path;
    fs::path destination, temporary;
};

[[noreturn]] void cannot_write(const std::string& option, const std::string& path, const std::string& why) {
    throw Error(ErrorCode::io, "cannot write " + describe(option, path) + ": " + why);
}

}  // namespace

void Outputs::input(const std::string& what, const std::string& path) {
    if (!path.empty()) inputs_.emplace_back(what, path);
}

void Outputs::output(const std::string& option, const std::string& path, Writer writer) {
    if (!path.empty()) outputs_.push_back({option, path, std::move(writer), false});
}

void Outputs::primary(const std::string& option, const std::string& path, Writer writer) {
    outputs_.push_back({option, path, std::move(writer), true});
}

void Outputs::check() const {
    // The primary output takes standard output only when no other output asked for it.
    const auto effective = [&](const Output& o) {
        if (!o.primary || !o.path.empty()) return o.path;
        for (const Output& other : outputs_) {
            if (!other.primary && other.path == "-") return std::string();
        }
        return std::string("-");
    };
    std::vector<std::pair<const Output*, std::string>> used;
    for (const Output& o : outputs_) {
        const std::string path = effective(o);
        if (!path.empty()) used.emplace_back(&o, path);
    }
    for (std::size_t i = 0; i < used.size(); ++i) {
        const Output& o = *used[i].first;
        const FileId id = identify(used[i].second);
        for (const auto& [what, path] : inputs_) {
            if (same_file(id, identify(path))) {
                std::string message = describe(o.option, used[i].second);
                message.append(" is ").append(what).append(" '").append(path);
                message.append("', an input: refusing to overwrite it");
                throw UsageError(message);
            }
        }
        for (std::size_t k = 0; k < i; ++k) {
            const Output& other = *used[k].first;
            if (used[i].second == "-" && used[k].second == "-") {
                throw UsageError(describe(other.option, "-") + " and " + describe(o.option, "-") +
                                 " would mix on standard output: give one of them a file");
            }
            if (same_file(id, identify(used[k].second)) && !id.null_device) {
                throw UsageError(describe(other.option, used[k].second) + " and " +
                                 describe(o.option, used[i].second) +
                                 " are the same file: each output needs its own");
            }
        }
    }
}

void Outputs::write_all() {
    check();
    std::vector<Pending> pending;
    const auto discard = [&pending] {
        for (const Pending& p : pending) {
            std::error_code ec;
            fs::remove(p.temporary, ec);
        }
    };
    std::vector<const Output*> to_stdout;
    bool primary_on_stdout = true;
    for (const Output& o : outputs_) {
        if (!o.primary && o.path == "-") primary_on_stdout = false;
    }
    try {
        for (const Output& o : outputs_) {
            if (o.path == "-" || (o.primary && o.path.empty())) {
                if (o.path == "-" || primary_on_stdout) to_stdout.push_back(&o);
                continue;
            }
            struct stat st {};
            const bool exists = ::stat(o.path.c_str(), &st) == 0;
            if (exists && !S_ISREG(st.st_mode)) {
                // A device or a pipe (/dev/null, a FIFO): written as it is, there is nothing to rename.
                const int fd = ::open(o.path.c_str(), O_WRONLY | O_CLOEXEC);
                if (fd < 0) cannot_write(o.option, o.path, std::strerror(errno));
                const std::string why = write_to(fd, o.writer);
                ::close(fd);
                if (!why.empty()) cannot_write(o.option, o.path, why);
                continue;
            }
            std::error_code ec;
            Pending p{o.option, o.path, exists ? fs::canonical(o.path, ec) : fs::absolute(o.path, ec), {}};
            if (ec) cannot_write(o.option, o.path, ec.message());
            std::string name =
                (p.destination.parent_path() / ("." + p.destination.filename().string() + ".XXXXXX"))
                    .string();
            const int fd = ::mkstemp(name.data());
            if (fd < 0) cannot_write(o.option, o.path, std::strerror(errno));
            p.temporary = name;
            pending.push_back(p);
            // The mode a new file gets (or the one the file had), not mkstemp's 0600.
            mode_t mode = 0;
            if (exists) {
                mode = st.st_mode & 07777;
            } else {
                const mode_t mask = ::umask(0);
                ::umask(mask);
                mode = 0666 & ~mask;
            }
            std::string why = ::fchmod(fd, mode) == 0 ? write_to(fd, o.writer) : std::strerror(errno);
            if (why.empty() && ::fsync(fd) != 0) why = std::strerror(errno);
            if (::close(fd) != 0 && why.empty()) why = std::strerror(errno);
            if (!why.empty()) cannot_write(o.option, o.path, why);
        }
        // Standard output last: a file that fails leaves nothing on it.
        for (const Output* o : to_stdout) {
            const std::string why = write_to(STDOUT_FILENO, o->writer);
            if (!why.empty()) cannot_write(o->option, "-", why);
        }
    } catch (...) {
        discard();
        throw;
    }
    for (std::size_t i = 0; i < pending.size(); ++i) {
        std::error_code ec;
        fs::rename(pending[i].temporary, pending[i].destination, ec);
        if (ec) {
            pending.erase(pending.begin(), pending.begin() + static_cast<long>(i));
            discard();
            cannot_write(pending.front().option, pending.front().path, ec.message());
        }
    }
}

}  // namespace starhorizon::cli
