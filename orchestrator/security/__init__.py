"""A show's security material: certificates (pki), the router's access control list (acl), Zenoh configs (configs)."""
