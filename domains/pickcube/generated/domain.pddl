(define (domain pickcube_inverse)
 (:requirements :strips :typing)
 (:types block pose)
 (:predicates 
             (at_pose ?a0 - block ?a1 - pose)
             (gripper_open)
             (tcp_near ?a0 - block)
             (holding ?a0 - block)
             (can_lift_to ?a0 - block ?a1 - pose ?a2 - pose)
             (not_at_pose ?a0 - block ?a1 - pose)
             (not_holding ?a0 - block)
 )
 (:action pick
  :parameters ( ?o - block ?p - pose)
  :precondition (and (at_pose ?o ?p) (gripper_open))
  :effect (and (holding ?o) (not_at_pose ?o ?p) (tcp_near ?o) (not (at_pose ?o ?p)) (not (gripper_open)) (not (not_holding ?o))))
 (:action place
  :parameters ( ?o - block ?p - pose)
  :precondition (and (holding ?o))
  :effect (and (at_pose ?o ?p) (gripper_open) (not_holding ?o) (tcp_near ?o) (not (holding ?o)) (not (not_at_pose ?o ?p))))
 (:action put
  :parameters ( ?o - block ?from - pose ?to - pose)
  :precondition (and (at_pose ?o ?from) (holding ?o) (not_at_pose ?o ?to))
  :effect (and (at_pose ?o ?to) (gripper_open) (not_at_pose ?o ?from) (not_holding ?o) (tcp_near ?o) (not (at_pose ?o ?from)) (not (holding ?o)) (not (not_at_pose ?o ?to))))
 (:action lift_to
  :parameters ( ?o - block ?from - pose ?to - pose)
  :precondition (and (at_pose ?o ?from) (can_lift_to ?o ?from ?to) (gripper_open) (tcp_near ?o))
  :effect (and (at_pose ?o ?to) (holding ?o) (not_at_pose ?o ?from) (not (at_pose ?o ?from)) (not (gripper_open)) (not (not_at_pose ?o ?to)) (not (not_holding ?o))))
)
