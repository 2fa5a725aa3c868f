// Pose and pulley geometry with three.js math (no rendering): base-frame points of the platform,
// camera pose composition, pulley swivel frames and cable tangent points.
import { Matrix4, Quaternion, Vector3 } from "three";

import type { Pose, Vector3 as Vec } from "./messages";

export function toVector(v: Vec | null | undefined, fallback = new Vector3()): Vector3 {
  return v ? new Vector3(v.x, v.y, v.z) : fallback.clone();
}

export function toQuaternion(q: Pose["orientation"] | null | undefined): Quaternion {
  if (!q || !(Math.abs(q.x) + Math.abs(q.y) + Math.abs(q.z) + Math.abs(q.w) > 0)) {
    return new Quaternion(); // unset orientation: identity
  }
  return new Quaternion(q.x, q.y, q.z, q.w).normalize();
}

export function poseMatrix(pose: Pose | null | undefined): Matrix4 {
  return new Matrix4().compose(toVector(pose?.position), toQuaternion(pose?.orientation), new Vector3(1, 1, 1));
}

/** Base-frame pose of a frame mounted on the platform: T_base_platform * T_platform_mount. */
export function composePoses(platform: Pose | null | undefined, mount: Pose | null | undefined): Matrix4 {
  return poseMatrix(platform).multiply(poseMatrix(mount));
}

/** Yaw [rad] about base z of a pose (for display). */
export function yawOf(pose: Pose | null | undefined): number {
  const q = toQuaternion(pose?.orientation);
  return Math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z));
}

/**
 * Reference direction of swivel angle 0 for a pulley axis: base x projected on the plane normal to
 * the axis (base y when the axis is along x). Swivel angles turn counter-clockwise about the axis.
 */
export function swivelReference(axis: Vector3): Vector3 {
  const k = axis.clone().normalize();
  const reference = new Vector3(1, 0, 0);
  if (Math.abs(k.dot(reference)) > 0.9) {
    reference.set(0, 1, 0);
  }
  return reference.sub(k.clone().multiplyScalar(reference.dot(k))).normalize();
}

/** Unit vector of the pulley plane, normal to the axis, at a swivel angle. */
export function swivelDirection(axis: Vector3, swivelAngle: number): Vector3 {
  const k = axis.clone().normalize();
  return swivelReference(k).applyAxisAngle(k, swivelAngle);
}

/** Swivel angle [rad] that turns the pulley plane towards a point. */
export function swivelAngleTowards(exit: Vector3, axis: Vector3, point: Vector3): number {
  const k = axis.clone().normalize();
  const u0 = swivelReference(k);
  const v0 = k.clone().cross(u0);
  const d = point.clone().sub(exit);
  return Math.atan2(d.dot(v0), d.dot(u0));
}

/**
 * Where the cable leaves a pulley of radius r towards an anchor point. The cable arrives along the
 * swivel axis at the exit point (travelling along +axis), wraps over the groove whose centre is r
 * from the exit point in the swivel direction, and leaves on the tangent towards the anchor.
 * Returns the exit point itself for a point pulley (r = 0) or an anchor inside the groove circle.
 */
export function cableTangentPoint(exit: Vector3, axis: Vector3, swivelAngle: number, radius: number, anchor: Vector3): Vector3 {
  if (!(radius > 0)) {
    return exit.clone();
  }
  const k = axis.clone().normalize();
  const u = swivelDirection(k, swivelAngle);
  const centre = exit.clone().addScaledVector(u, radius);
  const d = anchor.clone().sub(centre);
  const ds = d.dot(u);
  const dt = d.dot(k);
  const distance = Math.hypot(ds, dt);
  if (distance <= radius) {
    return exit.clone();
  }
  // In the pulley plane (s along u, t along k): the cable runs clockwise seen with u right and k
  // up, so it leaves at theta = phi + alpha with cos(alpha) = r / distance.
  const theta = Math.atan2(dt, ds) + Math.acos(radius / distance);
  return centre.addScaledVector(u, radius * Math.cos(theta)).addScaledVector(k, radius * Math.sin(theta));
}
