(define (domain stackcube_inverse)
 (:requirements :strips :typing)
 (:types block pose)
 (:predicates 
             (at_pose ?a0 - block ?a1 - pose)
             (on ?a0 - block ?a1_0 - block)
             (gripper_open)
             (tcp_near ?a0 - block)
             (holding ?a0 - block)
             (can_stack ?a0 - block ?a1 - pose ?a2 - block ?a3 - pose)
             (not_on ?a0 - block ?a1_0 - block)
 )
 (:action pick
  :parameters ( ?o - block ?p - pose)
  :precondition (and (at_pose ?o ?p) (gripper_open))
  :effect (and (holding ?o) (tcp_near ?o) (not (at_pose ?o ?p)) (not (gripper_open))))
 (:action unstack
  :parameters ( ?a - block ?b - block)
  :precondition (and (gripper_open) (on ?a ?b))
  :effect (and (holding ?a) (not_on ?a ?b) (tcp_near ?a) (not (gripper_open)) (not (on ?a ?b))))
 (:action place
  :parameters ( ?o - block ?p - pose)
  :precondition (and (holding ?o))
  :effect (and (at_pose ?o ?p) (gripper_open) (tcp_near ?o) (not (holding ?o))))
 (:action stack
  :parameters ( ?o - block ?from - pose ?base - block ?at - pose)
  :precondition (and (at_pose ?base ?at) (at_pose ?o ?from) (can_stack ?o ?from ?base ?at) (gripper_open) (tcp_near ?base) (tcp_near ?o))
  :effect (and (on ?o ?base) (not (at_pose ?o ?from)) (not (not_on ?o ?base))))
)
