#include "listener.hpp"

#include <new>

namespace cdpr::runtime::dds::detail {
namespace {

const ReaderCallbacks& reader_callbacks(void* arg) { return *static_cast<const ReaderCallbacks*>(arg); }
const WriterCallbacks& writer_callbacks(void* arg) { return *static_cast<const WriterCallbacks*>(arg); }

ListenerPtr create_listener(const void* arg) {
  dds_listener_t* listener = dds_create_listener(const_cast<void*>(arg));
  if (listener == nullptr) throw std::bad_alloc();
  return ListenerPtr(listener);
}

void on_data_available(dds_entity_t, void* arg) { reader_callbacks(arg).on_data_available(); }

void on_requested_deadline_missed(dds_entity_t, const dds_requested_deadline_missed_status_t status, void* arg) {
  reader_callbacks(arg).on_deadline_missed(
      DeadlineMissedStatus{status.total_count, status.total_count_change, status.last_instance_handle});
}

void on_liveliness_changed(dds_entity_t, const dds_liveliness_changed_status_t status, void* arg) {
  reader_callbacks(arg).on_liveliness_changed(
      LivelinessChangedStatus{status.alive_count, status.not_alive_count, status.alive_count_change,
                              status.not_alive_count_change, status.last_publication_handle});
}

void on_subscription_matched(dds_entity_t, const dds_subscription_matched_status_t status, void* arg) {
  reader_callbacks(arg).on_subscription_matched(MatchedStatus{status.total_count, status.total_count_change,
                                                              status.current_count, status.current_count_change,
                                                              status.last_publication_handle});
}

void on_requested_incompatible_qos(dds_entity_t, const dds_requested_incompatible_qos_status_t status, void* arg) {
  reader_callbacks(arg).on_incompatible_qos(
      IncompatibleQosStatus{status.total_count, status.total_count_change, status.last_policy_id});
}

void on_offered_deadline_missed(dds_entity_t, const dds_offered_deadline_missed_status_t status, void* arg) {
  writer_callbacks(arg).on_deadline_missed(
      DeadlineMissedStatus{status.total_count, status.total_count_change, status.last_instance_handle});
}

void on_liveliness_lost(dds_entity_t, const dds_liveliness_lost_status_t status, void* arg) {
  writer_callbacks(arg).on_liveliness_lost(LivelinessLostStatus{status.total_count, status.total_count_change});
}

void on_publication_matched(dds_entity_t, const dds_publication_matched_status_t status, void* arg) {
  writer_callbacks(arg).on_publication_matched(MatchedStatus{status.total_count, status.total_count_change,
                                                             status.current_count, status.current_count_change,
                                                             status.last_subscription_handle});
}

void on_offered_incompatible_qos(dds_entity_t, const dds_offered_incompatible_qos_status_t status, void* arg) {
  writer_callbacks(arg).on_incompatible_qos(
      IncompatibleQosStatus{status.total_count, status.total_count_change, status.last_policy_id});
}

}  // namespace

ListenerPtr make_reader_listener(const ReaderCallbacks* callbacks) {
  const ReaderCallbacks& c = *callbacks;
  if (!c.on_data_available && !c.on_deadline_missed && !c.on_liveliness_changed && !c.on_subscription_matched &&
      !c.on_incompatible_qos) {
    return nullptr;
  }
  ListenerPtr listener = create_listener(callbacks);
  if (c.on_data_available) dds_lset_data_available(listener.get(), on_data_available);
  if (c.on_deadline_missed) dds_lset_requested_deadline_missed(listener.get(), on_requested_deadline_missed);
  if (c.on_liveliness_changed) dds_lset_liveliness_changed(listener.get(), on_liveliness_changed);
  if (c.on_subscription_matched) dds_lset_subscription_matched(listener.get(), on_subscription_matched);
  if (c.on_incompatible_qos) dds_lset_requested_incompatible_qos(listener.get(), on_requested_incompatible_qos);
  return listener;
}

ListenerPtr make_writer_listener(const WriterCallbacks* callbacks) {
  const WriterCallbacks& c = *callbacks;
  if (!c.on_deadline_missed && !c.on_liveliness_lost && !c.on_publication_matched && !c.on_incompatible_qos) {
    return nullptr;
  }
  ListenerPtr listener = create_listener(callbacks);
  if (c.on_deadline_missed) dds_lset_offered_deadline_missed(listener.get(), on_offered_deadline_missed);
  if (c.on_liveliness_lost) dds_lset_liveliness_lost(listener.get(), on_liveliness_lost);
  if (c.on_publication_matched) dds_lset_publication_matched(listener.get(), on_publication_matched);
  if (c.on_incompatible_qos) dds_lset_offered_incompatible_qos(listener.get(), on_offered_incompatible_qos);
  return listener;
}

}  // namespace cdpr::runtime::dds::detail
