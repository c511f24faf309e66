#pragma once
// A DDS domain id no other test on this machine is using: each id is guarded by an flock on
// /tmp/sintonia-test-domains/<id>.lock, held for the life of the object (released if the test dies).
namespace sintonia::testing {

class DomainLease {
 public:
  DomainLease();  // claims the first free id in 100..232; aborts if none is free
  ~DomainLease();
  DomainLease(const DomainLease&) = delete;
  DomainLease& operator=(const DomainLease&) = delete;
  int id() const { return id_; }

 private:
  int id_ = -1;
  int fd_ = -1;
};

}  // namespace sintonia::testing
