(define (problem stackcube_undo_stack-problem)
 (:domain stackcube_inverse)
 (:objects
   cubea cubeb - block
   srca srcb - pose
 )
 (:init
              (at_pose cubeb srcb)
              (can_stack cubea srca cubeb srcb)
              (gripper_open)
              (not_on cubea cubea)
              (not_on cubeb cubea)
              (not_on cubeb cubeb)
              (on cubea cubeb)
              (tcp_near cubea)
              (tcp_near cubeb)
 )
 (:goal (and 
           (at_pose cubeb srcb)
           (at_pose cubea srca)
           (gripper_open)
           (tcp_near cubeb)
           (tcp_near cubea)
           (not_on cubea cubeb)
        )
 )
)
