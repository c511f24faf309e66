#include "domain.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>
#include <string>

namespace sintonia::testing {

DomainLease::DomainLease() {
  const std::string dir = "/tmp/sintonia-test-domains";
  mkdir(dir.c_str(), 0777);
  for (int id = 100; id <= 232; ++id) {
    const std::string path = dir + "/" + std::to_string(id) + ".lock";
    const int fd = open(path.c_str(), O_CREAT | O_RDWR | O_CLOEXEC, 0666);
    if (fd < 0) continue;
    if (flock(fd, LOCK_EX | LOCK_NB) == 0) {
      id_ = id;
      fd_ = fd;
      return;
    }
    close(fd);
  }
  std::abort();
}

DomainLease::~DomainLease() {
  if (fd_ >= 0) close(fd_);  // releases the lock
}

}  // namespace sintonia::testing
