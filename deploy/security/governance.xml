<?xml version="1.0" encoding="UTF-8"?>
<!--
  DDS Security governance of every cell (OMG DDS Security 1.1, 9.4.1.2). Signed by the permissions
  CA with deploy/security/make-certs.sh (openssl smime -sign), the signed copy is governance.p7s.
  - Only authenticated participants (identity CA of the deployment) join; unauthenticated ones are
    ignored: they neither discover nor receive nor inject anything.
  - Join, read and write access control on every topic: each identity may write only the topics of
    its permissions document (deploy/security/writers.txt).
  - Discovery and liveliness encrypted, submessages signed, payloads encrypted (AES-GCM).
  Domain ids: 0..230, the most DDS Security accepts (its parser rejects 231 and 232, which the
  runtime kMaxDomainId still allows: do not run a secured cell on those two).
-->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="https://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains>
        <id_range>
          <min>0</min>
          <max>230</max>
        </id_range>
      </domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>NONE</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>SIGN</metadata_protection_kind>
          <data_protection_kind>ENCRYPT</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
