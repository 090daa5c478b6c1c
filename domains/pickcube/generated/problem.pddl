(define (problem pickcube_undo_lift_to-problem)
 (:domain pickcube_inverse)
 (:objects
   cube - block
   src goal_ - pose
 )
 (:init
              (at_pose cube goal_)
              (can_lift_to cube src goal_)
              (holding cube)
              (not_at_pose cube src)
              (tcp_near cube)
 )
 (:goal (and 
           (at_pose cube src)
           (gripper_open)
           (tcp_near cube)
           (not_at_pose cube goal_)
           (not_holding cube)
        )
 )
)
