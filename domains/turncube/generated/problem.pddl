(define (problem turncube_undo_turn_to-problem)
 (:domain turncube_inverse)
 (:objects
   cube - block
   src goal_ - pose
 )
 (:init
              (at_pose cube goal_)
              (can_turn_to cube src goal_)
              (gripper_open)
              (not_at_pose cube src)
              (tcp_near cube)
 )
 (:goal (and 
           (at_pose cube src)
           (gripper_open)
           (oriented cube src)
           (tcp_near cube)
           (not_at_pose cube goal_)
        )
 )
)
